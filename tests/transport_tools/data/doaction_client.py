#!/usr/bin/env python
"""Calls a DoAction server with the constants of DoAction.srv (unmodified rospy code)."""
import rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionRequest

if __name__ == "__main__":
    rospy.init_node("doaction_client")
    name = rospy.get_param("~service", "/action_provider/service_left")
    rospy.wait_for_service(name, 15)
    call = rospy.ServiceProxy(name, DoAction)
    for action, objects in [(DoActionRequest.LIST_OBJECTS, []), (DoActionRequest.ACTION_HOME, []),
                            ("get_pass", [1]), ("get_pass", []), ("get_pass", [7]), ("dance", [])]:
        res = call(action, objects)
        print(f"{action} {objects} -> {res.success} {res.response!r}", flush=True)
    res = call(DoActionRequest(action=DoActionRequest.ACTION_RELEASE))
    print("release ->", res.success, repr(res.response), flush=True)
