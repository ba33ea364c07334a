# Parameters of the fake arm node fake_arm (fake_arm_node), for
#   fake_arm_node --ros-args --params-file config/fake_arm.yaml
# SI units: radians, seconds, hertz. Doubles need a decimal point (ROS parameters are typed).
# The key /**/fake_arm applies these values to a node named fake_arm in any namespace (e.g.
# --ros-args -r __ns:=/arm1); a second --params-file or -p name:=value given after this file
# overrides single values.
/**/fake_arm:
  ros__parameters:
    # With robot_description set, the joint names are the URDF's: joint_names is then only
    # checked (left at [joint1, joint2] it takes the URDF's, anything else must equal them).
    joint_names: [joint1, joint2]          # as the planner's joint_names
    # Start state: the arm at the paper's start (1.7, 0.8) m, elbow down (theta2 >= 0); without
    # this file the node starts at its built-in default (0, 0).
    initial_positions: [0.08996508463129005, 0.6997549963688924]   # rad
    publish_rate: 50.0                     # Hz of joint_states
    time_scale: 1.0                        # 1.0 real time; 10.0 plays ten times faster
    start_tolerance: 0.01                  # rad a trajectory may start from the state; 0: off
    # Standing in for robot_state_publisher: URDF XML published latched on robot_description
    # (reliable, transient_local, depth 1); '' publishes nothing. It must be a planar chain of
    # two revolute joints from base_frame to tip_link, or the node refuses to start. On the
    # command line the value is YAML: quote the XML in single quotes (a URDF without any), e.g.
    #   -p "robot_description:='$(cat config/two_link_arm.urdf)'"
    # or give it in a second params file as a block scalar (robot_description: |).
    robot_description: ''
    base_frame: base_link                  # the URDF link joint 1 hangs from
    tip_link: tool0                        # the URDF's end-effector link
