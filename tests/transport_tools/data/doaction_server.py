#!/usr/bin/env python
"""A DoAction server in the style of the original action provider (unmodified rospy code)."""
import rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionRequest, DoActionResponse

OBJECTS = {1: "leg_1", 2: "top"}


def handle(req):
    res = DoActionResponse()
    if req.action == DoActionRequest.LIST_OBJECTS:
        res.success = True
        res.response = ", ".join(f"{k} {v}" for k, v in sorted(OBJECTS.items()))
    elif req.action == DoActionRequest.ACTION_HOME:
        res.success = True
    elif req.action == "get_pass":
        if not req.objects:
            res.response = DoActionResponse.NO_OBJ
        elif any(o not in OBJECTS for o in req.objects):
            res.response = DoActionResponse.OBJ_NOT_IN_DB
        else:
            res.success = True
            res.response = OBJECTS[req.objects[0]]
    else:
        res.response = DoActionResponse.ACT_NOT_IN_DB
    return res


if __name__ == "__main__":
    rospy.init_node("action_provider")
    rospy.Service("/action_provider/service_left", DoAction, handle)
    print("ready", flush=True)
    rospy.spin()
