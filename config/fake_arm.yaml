# Parameters of the fake arm node fake_arm (fake_arm_node), for
#   fake_arm_node --ros-args --params-file config/fake_arm.yaml
# SI units: radians, seconds, hertz. Doubles need a decimal point (ROS parameters are typed).
# The key /**/fake_arm applies these values to a node named fake_arm in any namespace (e.g.
# --ros-args -r __ns:=/arm1); a second --params-file or -p name:=value given after this file
# overrides single values.
/**/fake_arm:
  ros__parameters:
    # joint_names (string[]) is not set here, so the joints are the URDF's movable ones in
    # file order with robot_description, else the paper's [joint1, joint2] (the planner's
    # joint_names). Set, they are exactly those (with a URDF: movable joints of it), e.g.
    #   joint_names: [shoulder, elbow]
    # (an empty list cannot be written in a parameters file: leave the key out instead).
    # Start state, one value per joint: the arm at the paper's start (1.7, 0.8) m, elbow down
    # (theta2 >= 0); another arm needs its own, e.g. -p "initial_positions:=[0.0, ...]" (without
    # this file every joint starts at 0, or at its nearest URDF limit).
    initial_positions: [0.08996508463129005, 0.6997549963688924]   # rad
    publish_rate: 50.0                     # Hz of joint_states
    time_scale: 1.0                        # 1.0 real time; 10.0 plays ten times faster
    start_tolerance: 0.01                  # rad a trajectory may start from the state; 0: off
    # Standing in for robot_state_publisher: URDF XML published latched on robot_description
    # (reliable, transient_local, depth 1); '' publishes nothing. Any URDF with a movable joint
    # (the two-link arm, a Panda, a UR5); mesh names in it are not resolved here. On the
    # command line the value is YAML: quote the XML in single quotes (a URDF without any), e.g.
    #   -p "robot_description:='$(cat config/two_link_arm.urdf)'"
    # or give it in a second params file as a block scalar (robot_description: |).
    robot_description: ''
    # Both set: the URDF must link base_frame to tip_link by a chain (the planner's frame_id
    # and tip_link), or the node refuses to start; '' and '' check nothing.
    base_frame: ''
    tip_link: ''
