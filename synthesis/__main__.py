import os
import sys

if len(sys.argv) > 1 and sys.argv[1] == "say":
    # say multiplies small matrices per frame, where a multi-threaded BLAS only adds contention
    # (measured: 0.97 s against 0.79 s for a 10-second sentence).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from synthesis.cli import main

sys.exit(main())
