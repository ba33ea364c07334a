<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for benchmarks/cloud_load.py (- -big-shm): a shared-memory transport whose
  segment holds a 300,000-point cloud (4.8 MB at 16 bytes a point). With the default 0.5 MB
  segment such a message goes over UDP fragments, and with best effort most are lost on this
  machine (about 1 cloud a second of 10 delivered to another process).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_big</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
      <maxMessageSize>16777216</maxMessageSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="big_shm" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>shm_big</transport_id></userTransports>
      <useBuiltinTransports>true</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
