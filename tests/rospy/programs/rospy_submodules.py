#!/usr/bin/env python
# Code written against rospy's submodules: exceptions, rostime, names, msg, impl.validators, core.
import io
import pickle

import rospy
import rospy.rostime
import rospy.names
import rospy.msg
import rospy.impl.validators
from rospy.exceptions import ROSException, ROSInterruptException, ROSTimeMovedBackwardsException
from rospy.core import parse_rosrpc_uri
from std_msgs.msg import String, Header

print("hierarchy", issubclass(ROSInterruptException, ROSException), issubclass(ROSInterruptException, KeyboardInterrupt),
      issubclass(ROSTimeMovedBackwardsException, ROSInterruptException),
      issubclass(rospy.exceptions.TransportTerminated, rospy.ROSInternalException))
print("same", rospy.exceptions.ROSException is rospy.ROSException, rospy.rostime.Time is rospy.Time,
      rospy.Header is Header, rospy.msg.AnyMsg is rospy.AnyMsg)
print("scoped", rospy.names.scoped_name('/ns/node', '/ns/name'), rospy.names.canonicalize_name('/foo//bar/'))
print("resolve", rospy.names.resolve_name('~foo', '/ns1/ns2'), rospy.names.resolve_name('foo', '/ns1/ns2/'))
v = rospy.names.valid_name('p', True)
print("valid", v('~x', '/node'))
try:
    v('Bob Barker', '/node')
except rospy.impl.validators.ParameterInvalid:
    print("ParameterInvalid")
print("rosrpc", parse_rosrpc_uri('rosrpc://host:1234'))
b = io.BytesIO()
String("hello").serialize(b)
print("serialize", b.getvalue())
b = io.BytesIO()
rospy.msg.serialize_message(b, 7, Header(0, rospy.Time(1, 2), 'map'))
q = []
b.seek(len(b.getvalue()))
rospy.msg.deserialize_messages(b, q, Header)
print("framed", q[0].seq, q[0].stamp.secs, q[0].frame_id, b.tell())
print("args", rospy.msg.args_kwds_to_message(String, ('x',), None).data,
      rospy.msg.args_kwds_to_message(String, (), {'data': 'y'}).data)
try:
    rospy.msg.args_kwds_to_message(Header, (String('z'),), None)
except TypeError:
    print("TypeError on the wrong type")
t = rospy.Time(5, 500000000)
d = rospy.Duration(1, 700000000)
print("time", (t + d).to_sec(), (t - d).to_sec(), (t - rospy.Time(1)).to_sec(), (d * 2).to_sec(), -d < d)
print("pickle", pickle.loads(pickle.dumps(t)) == t, pickle.loads(pickle.dumps(d)) == d)
print("anymsg", rospy.AnyMsg._type, rospy.AnyMsg._md5sum)
try:
    rospy.AnyMsg().serialize(io.BytesIO())
except Exception as e:
    print("AnyMsg serialize refused")
