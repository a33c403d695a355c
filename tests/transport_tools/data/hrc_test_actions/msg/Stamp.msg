# when a countdown step happened
time stamp
string label
