"""Environment throughput from Python (same as ``srl-gym bench env``): core physics, Gymnasium env per
control mode, vector env, SB3 adapter, memory per env, MuJoCo and Pusher-v5 reference points.

Usage: ``python benchmarks/bench_env.py [--json FILE] [--min-time S]``; the implementation lives in
:mod:`srl_gym.bench.env` so the installed ``srl-gym`` command can run it too.
"""

from srl_gym.bench.env import main

if __name__ == "__main__":
    raise SystemExit(main())
