"""A bag writer to be killed: writes ``/light`` at 100 Hz into the bag folder ``argv[1]`` and,
every 10 messages, how many it has written into the file ``argv[2]`` (whole or not at all: a
temporary file, then a rename). The kill -9 test (``tests/ros/test_bag_crash.py``) and the hardening
benchmark (``benchmarks/bench_hardening.py``) run it and kill it with SIGKILL.
"""

import os
import sys
import time

from sourceseek.ros.bag import BagWriter, _typestore

ts = _typestore()
bag = BagWriter(sys.argv[1])
msg = ts.types["std_msgs/msg/Float64"](data=0.0)
for k in range(1, 100000):
    msg.data = float(k)
    bag.write("/light", "std_msgs/msg/Float64", k * 10_000_000, msg)  # 100 Hz stamps
    if k % 10 == 0:
        with open(sys.argv[2] + ".tmp", "w") as f:
            f.write(str(k))
        os.replace(sys.argv[2] + ".tmp", sys.argv[2])
    time.sleep(0.01)
