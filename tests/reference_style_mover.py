#!/usr/bin/env python3
"""The loop of the reference's stage-3 `moving_obstacle` node, restated for the tests (the project does not ship the
reference's code): forever, wait for the next /gazebo/model_states with a new subscriber, publish the group's pose
from it with angular.z = 0.5 on /gazebo/set_model_state, then sleep 0.1 s of wall time."""
import time

import rospy
from gazebo_msgs.msg import ModelState, ModelStates

rospy.init_node("moving_obstacle")
pub = rospy.Publisher("gazebo/set_model_state", ModelState, queue_size=1)
while not rospy.is_shutdown():
    try:
        states = rospy.wait_for_message("gazebo/model_states", ModelStates)
    except rospy.ROSInterruptException:
        break
    if "obstacle" in states.name:
        msg = ModelState(model_name="obstacle", pose=states.pose[states.name.index("obstacle")])
        msg.twist.angular.z = 0.5
        pub.publish(msg)
        time.sleep(0.1)
