"""A random state of a Pinocchio model, shared by the reference writer and the binding's tests."""

import numpy as np


def random_state(model, rng):
    """A random (q, v, a): unit quaternions, joints within their limits (or +-pi without)."""
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        iq = jm.idx_q
        if jm.nq == 7:
            q[iq : iq + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        else:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
                lo, hi = -np.pi, np.pi
            q[iq] = rng.uniform(lo, hi)
    v = rng.normal(size=model.nv)
    a = rng.normal(size=model.nv)
    return q, v, a
