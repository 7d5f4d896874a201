"""Acceleration of the implicit fixed-point loop (docs/method.md section 6).

The implicit step iterates x -> G(x), where x holds the fluid positions and
velocities and G is one pass (predictor, pressure solve, corrector). The paper
under-relaxes: x_{k+1} = x_k + beta (G(x_k) - x_k). Anderson mixing keeps the last
m pairs of iterates and residuals f_k = G(x_k) - x_k and takes the combination of
them whose residual is smallest in the least-squares sense:

    gamma   = argmin || f_k - dF gamma ||,   dF = [f_k - f_{k-1}, ...]
    x_{k+1} = x_k + beta f_k - (dX + beta dF) gamma

(Walker & Ni 2011, "type II"). With m = 0 it is the paper's relaxation.
"""
import numpy as np


class AndersonMixer:
    """x_{k+1} from x_k and G(x_k), with a memory of ``depth`` steps.

    The history is dropped when the residual grows by more than ``restart`` times
    the smallest seen (the least-squares model is then no longer trustworthy), and
    the step falls back to plain relaxation.
    """

    def __init__(self, depth=3, beta=0.4, restart=10.0):
        self.depth, self.beta, self.restart = depth, beta, restart
        self.x_prev = self.f_prev = None
        self.dx, self.df = [], []
        self.best = np.inf

    def update(self, x, gx):
        f = gx - x
        norm = float(np.linalg.norm(f))
        if self.x_prev is not None:
            self.dx.append(x - self.x_prev)
            self.df.append(f - self.f_prev)
            if len(self.dx) > self.depth:
                self.dx.pop(0)
                self.df.pop(0)
        if norm > self.restart * self.best:
            self.dx, self.df = [], []
        self.best = min(self.best, norm)
        self.x_prev, self.f_prev = x, f
        step = x + self.beta * f
        if self.dx:
            dF = np.column_stack(self.df)
            # the least-squares gamma from its normal equations (m x m, m <= depth): the
            # same minimiser, at a fraction of the cost of factoring dF itself
            gamma, *_ = np.linalg.lstsq(dF.T @ dF, dF.T @ f, rcond=None)
            step = step - (np.column_stack(self.dx) + self.beta * dF) @ gamma
        return step
