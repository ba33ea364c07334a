# Parameters of the fake arm node fake_arm (fake_arm_node), for
#   fake_arm_node --ros-args --params-file config/fake_arm.yaml
# SI units: radians, seconds, hertz. Doubles need a decimal point (ROS parameters are typed).
fake_arm:
  ros__parameters:
    joint_names: [joint1, joint2]          # as the planner's joint_names
    # Start state: the arm at the paper's start (1.7, 0.8) m, elbow down (theta2 >= 0); without
    # this file the node starts at its built-in default (0, 0).
    initial_positions: [0.08996508463129005, 0.6997549963688924]   # rad
    publish_rate: 50.0                     # Hz of joint_states
    time_scale: 1.0                        # 1.0 real time; 10.0 plays ten times faster
    start_tolerance: 0.01                  # rad a trajectory may start from the state; 0: off
