"""Calls Pinocchio's native ``rnea`` on a URDF a given number of times (run under callgrind by
``bench --instructions --pinocchio``; the count is read from the C++ function, not Python)."""

from __future__ import annotations

import sys


def main(urdf: str, calls: int) -> None:
    import numpy as np
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    rng = np.random.default_rng(1)
    poses = [pin.randomConfiguration(model) for _ in range(64)]
    velocity, acceleration = rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)
    for i in range(calls):
        pin.rnea(model, data, poses[i % 64], velocity, acceleration)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
