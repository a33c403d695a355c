#!/usr/bin/env python
# Calls with and without extra headers.
import rospy
from human_robot_collaboration_msgs.srv import DoAction

if __name__ == '__main__':
    rospy.init_node('header_client')
    rospy.wait_for_service('jar', 20)
    with_headers = rospy.ServiceProxy('jar', DoAction, headers={'cookies': 'oatmeal'})
    print("with", with_headers('a', []).response, flush=True)
    print("persistent", rospy.ServiceProxy('jar', DoAction, persistent=True,
                                           headers={'cookies': 'ginger'})('a', []).response, flush=True)
    print("plain", rospy.ServiceProxy('jar', DoAction)('a', []).success, flush=True)
