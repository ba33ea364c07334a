# One collision object of the scene, with the fields of moveit_msgs/CollisionObject that the
# trajga planner uses, under the same names. Topic `collision_objects` and the `collision_objects`
# field of the PlanTrajectory goal and the ComputeTrajectory request. SI units: metres.
# Primitives: BOX (dimensions x, y, z), SPHERE (radius), CYLINDER (height along local z, radius);
# each is placed by the pose of the same index in `primitive_poses`, in header.frame_id
# ('' = the planning frame) composed with `pose`.

byte ADD=0                                 # add the object; an ADD with a known id replaces it
byte REMOVE=1                              # remove the object with this id ('' = every object)

std_msgs/Header header                     # frame of the poses; '' or the planning frame
geometry_msgs/Pose pose                    # the object's pose; primitive poses are relative to it
string id                                  # the object's name, unique in the scene
shape_msgs/SolidPrimitive[] primitives     # shapes of the object
geometry_msgs/Pose[] primitive_poses       # one pose per primitive, relative to `pose`
byte operation                             # ADD or REMOVE
