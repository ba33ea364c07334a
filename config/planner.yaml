# Parameters of the planner node trajga_planner (planner_node), for
#   planner_node --ros-args --params-file config/planner.yaml
# SI units (REP 103): metres, radians, seconds. Doubles must be written with a decimal point
# (1.0, not 1): ROS parameters are typed and an integer is refused for a double.
# The arm is the paper's (Tian & Collins 2004): L = 1, 1 m, both joints limited to 0..pi.
# When a URDF arrives on robot_description (e.g. from robot_state_publisher, or the fake arm's
# robot_description parameter), its joint names, link lengths, joint limits and velocity limits
# replace the arm section's values below; a URDF the planner cannot use is refused (logged) and
# the geometry stays as it was.
# The key /**/trajga_planner applies these values to a node named trajga_planner in any
# namespace (e.g. --ros-args -r __ns:=/arm1); a second --params-file or -p name:=value given
# after this file overrides single values.
/**/trajga_planner:
  ros__parameters:
    # --- arm
    joint_names: [joint1, joint2]          # base first; as in joint_states and the trajectory
    link_lengths: [1.0, 1.0]               # L1, L2 (m)
    joint_limits_lower: [0.0, 0.0]         # rad
    joint_limits_upper: [3.141592653589793, 3.141592653589793]   # rad
    elbow: down                            # down: theta2 >= 0; up: theta2 <= 0
    # --- scene
    clearance: 0.02                        # m kept between every link and every obstacle
    frame_id: base_link                    # poses in another frame are refused (no tf)
    tip_link: tool0                        # URDF: the arm is read from frame_id down to this link
    planning_joints: ['']                  # serial arm: the planned joints; [''] = every movable one
    # --- objective and sampling
    mu: 0.5                                # weight of joint 1 in T = mu T1 + (1 - mu) T2
    interior_points: 2                     # k: interior points of the Hermite path
    steps: 40                              # m: samples along a candidate path
    # --- time parameterisation (one value for all joints, or one per joint)
    max_velocity: [1.0, 1.0]               # rad/s
    max_acceleration: [2.0, 2.0]           # rad/s^2
    # --- GA: a preset, then the overrides below (0, -1 or '' keep the preset's value).
    # The presets (trajga_ros/ga/config.py PRESETS), as "default / paper":
    #   default: tuned (see the README's benchmark), also with Gray-coded genes and the path
    #   written in polar coordinates about the base; paper: Tian & Collins (2004), section 5.
    # max_planning_time and seed below replace the preset's in both (the paper preset's own
    # budget of 60 s does not apply to the node).
    preset: default                        # default or paper
    seed: -1                               # -1: a fresh seed for every plan
    max_planning_time: 5.0                 # s, enforced by the GA and a watchdog
    population_size: 0                     # 0: preset's (24 / 120)
    generations: 0                         # 0: preset's (30 / 500)
    bits: 0                                # 0: preset's (12 / 12)
    selection: ''                          # '': preset's (tournament / roulette)
    selection_pressure: -1.0               # -1: preset's (4.0 / 4.0, roulette only); 0..20
    tournament_size: 0                     # 0: preset's (2 / 2, tournament only)
    crossover: ''                          # '': preset's (uniform / single_point)
    crossover_rate: -1.0                   # -1: preset's (0.9 / 0.3); 0..1
    mutation_rate: -1.0                    # -1: preset's (0.03 / 0.005); 0..1 per bit
    elitism: -1                            # -1: preset's (2 / 0); best individuals kept
    stagnation_generations: -1             # -1: preset's (6 / 0); 0 never stops early
    # --- the arm's state and execution (action plan_trajectory with execute: true)
    max_joint_state_age: 1.0               # s; older joint_states: START_STATE_STALE; 0: off
    goal_tolerance: 0.01                   # rad per joint from the last point to have arrived
    execution_start_timeout: 2.0           # s for the arm to start moving, else CONTROL_FAILED
    execution_time_margin: 2.0             # s beyond the trajectory's duration to arrive
    max_tracking_error: 0.05               # rad the moving arm may leave its path; 0: off
    # --- replanning (plan_trajectory with execute and replan: true)
    max_replans: 5                         # replans per goal at most; 0: stop, do not replan
    # --- behaviour
    auto_plan: false                       # plan whenever a new target_pose arrives
