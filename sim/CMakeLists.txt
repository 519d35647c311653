# simulator library and mocap-sim
