"""Every benchmark, printed (``make bench``)."""

import bench_compare
import bench_core
import bench_hardening
import bench_ros
import bench_scale
import bench_suites
import bench_tb3

if __name__ == "__main__":
    bench_core.main()
    print()
    bench_tb3.main()
    print()
    bench_compare.main()
    print()
    bench_ros.main()
    print()
    bench_suites.main()
    print()
    bench_scale.main()
    print()
    bench_hardening.main()
