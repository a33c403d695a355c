#!/usr/bin/env python
# A service printing the client headers its handler sees.
import rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse


def handle(req):
    header = req._connection_header
    print("call cookies", header.get('cookies'), "service", header.get('service'), flush=True)
    return DoActionResponse(True, str(header.get('callerid')))


if __name__ == '__main__':
    rospy.init_node('header_server')
    rospy.Service('jar', DoAction, handle)
    print("ready", flush=True)
    rospy.spin()
