"""v2g against the Python stack on the same network and the same session.

Both sides run in this one Python process, warm: v2g through its Python package (`python/`,
the same Rust library as the CLI, called in-process), the Python stack after its jit
compilation and CVXPY's first canonicalisation. The trained network comes from
`Model.export()` (what `v2g export` writes); the session (prices, temperatures, bounds) from
`Model.schedule()` and the session file. The script rebuilds J in JAX and Ω in CVXPY and
measures

1. one projected-gradient iteration in Python: `jax.jit(jax.value_and_grad(J))` plus the
   Euclidean projection onto Ω as a parametrised CVXPY problem solved by Clarabel; against
   one iteration of v2g's projected Newton (gradient, curvature and one Newton-step QP) and of
   its FISTA reference path (burn autodiff gradient and projection), from the solve timings
   that each schedule reports (`solve_ms` over its iterations);
2. the exact problem: the cone program in CVXPY (`cp.logistic` for softplus, `cp.exp` for the
   calendar part, a second-order cone for the throughput term) solved by Clarabel, against
   the same cone program in v2g (`method="conic"`).

It checks that both sides solve the same problem: J of v2g's schedule evaluated by the JAX
rebuild equals v2g's J, and the CVXPY optimum equals v2g's certified optimum.

    python3 -m venv .bench-venv && .bench-venv/bin/pip install -r bench/python/requirements.txt
    .bench-venv/bin/pip install ./python      # v2g's package, a release build (about 10 min)
    .bench-venv/bin/python bench/python/compare.py --checkpoint checkpoints/picnn

Prints a table; `--json` prints the figures as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import tomllib

import cvxpy as cp
import jax
import jax.numpy as jnp
import numpy as np
import v2g

jax.config.update("jax_enable_x64", True)
DELTA = 0.02  # THROUGHPUT_SMOOTHING of the model


def affine(stats, value):
    value = np.log1p(np.maximum(value, 0.0)) if stats["log1p"] else value
    return (value - stats["mean"]) / stats["std"]


def dense(layer):
    weight = np.asarray(layer["weight"], dtype=float).reshape(layer["d_in"], layer["d_out"])
    bias = None if layer["bias"] is None else np.asarray(layer["bias"], dtype=float).reshape(-1)
    return weight, bias


def apply(layer, u):
    weight, bias = dense(layer)
    out = u @ weight
    return out if bias is None else out + bias


def log_scale(scale, x):
    """Σᵢₖ out·tanh(x[columns[i]]·weight + bias) + Σⱼ power·x[power_columns[j]] + out_bias."""
    total = scale["out_bias"]
    for i, column in enumerate(scale["columns"]):
        w, b, o = (np.asarray(scale[k][i]) for k in ("weight", "bias", "out"))
        total = total + np.sum(o * np.tanh(x[column] * w + b))
    for column, power in zip(scale["power_columns"], scale["power"]):
        total = total + power * x[column]
    return total


class Picnn:
    """The cycling PICNN f(v) with its x-path constant (x = 1): every gate is a constant."""

    def __init__(self, net):
        u = np.array([1.0])
        self.layers = []
        for i, layer in enumerate(net["layers"]):
            y_gate = apply(layer["y_gate"], u)[0]
            y_weight, _ = dense(layer["y"])
            slope = y_weight.reshape(-1) * y_gate  # pre = v·slope + offset + z-term
            offset = apply(layer["u"], u)
            wz = None
            if layer["z"] is not None:
                gate = np.maximum(apply(layer["gate"], u), 0.0)
                wz = gate[:, None] * dense(layer["z"])[0]  # W⁽ᶻ⁾ ≥ 0 times relu gates ≥ 0
            self.layers.append((slope, offset, wz))
            if i < len(net["x_path"]):
                u = np.tanh(apply(net["x_path"][i], u))

    def jax(self, v):
        """f at each entry of the vector v."""
        z = None
        for slope, offset, wz in self.layers:
            pre = v[:, None] * slope + offset
            if wz is not None:
                pre = pre + z @ wz
            z = jax.nn.softplus(pre)
        return z[:, 0]

    def cvxpy(self, v, steps):
        z = None
        for slope, offset, wz in self.layers:
            pre = cp.reshape(v, (steps, 1), order="C") @ slope[None, :] + np.tile(offset, (steps, 1))
            if wz is not None:
                pre = pre + z @ wz
            z = cp.logistic(pre)
        return z[:, 0]


class Problem:
    """J and Ω of one session, as v2g defines them (see src/schedule/conditioned.rs)."""

    def __init__(self, weights, session, result):
        norm = weights["normalization"]
        self.steps = len(result["power_kw"])
        self.dt = session["dt_h"]
        capacity = session["capacity_kwh"]
        self.rho = result["rho"]
        self.import_dt = np.asarray(result["import_eur_per_kwh"]) * self.dt
        self.export_dt = np.asarray(result["export_eur_per_kwh"]) * self.dt
        temperature = np.asarray(result["temperature_c"])
        x_of = lambda t: np.array(
            [affine(norm["age_days"], session["age_days"]), affine(norm["temperature_c"], t)]
            + ([affine(norm["efc"], session["efc"])] if norm.get("efc") else [])
        )
        states = [x_of(t) for t in temperature]
        self.log_a = np.array([log_scale(weights["calendar_scale"], x) for x in states])
        self.b = np.exp([log_scale(weights["cycling_scale"], x) for x in states])
        self.kappa = weights["soc_exponent"] or 0.0
        self.soc = norm.get("soc")
        self.c_std = norm["c_rate"]["std"]
        self.v0 = affine(norm["c_rate"], 0.0)
        self.a = weights["throughput"]
        self.f = Picnn(weights["cycling"])
        self.f0 = float(self.f.jax(jnp.array([self.v0]))[0])
        self.floor = weights.get("floor")  # the cycling floor: smax(u, slope·h) (src/model/floor.rs)
        self.w = (1 - self.rho) * session["gamma_eur_per_kwh"] * capacity * norm["rate_scale_per_h"] * self.dt
        eta_c = session.get("eta_charge", session.get("eta", 0.9))
        eta_d = session.get("eta_discharge", session.get("eta", 0.9))
        split = session.get("efficiency", "split") == "split"
        self.k_plus = eta_c * self.dt / capacity
        self.k_minus = (1 / eta_d if split else eta_d) * self.dt / capacity
        self.e0, self.e_min, self.e_max = session["e0"], session["e_min"], session["e_max"]
        self.final = (max(self.e_min, session["e_des"] - session["eps"]), min(self.e_max, session["e_des"] + session["eps"]))
        self.p_max = session["p_max_kw"]
        self.discharge_max = self.p_max if session.get("allow_discharge", True) else 0.0

    def j_jax(self, x):
        plus, minus = x[: self.steps], x[self.steps :]
        step = self.k_plus * plus - self.k_minus * minus
        e = self.e0 + jnp.cumsum(step)
        previous = jnp.concatenate([jnp.array([self.e0]), e[:-1]])
        y = 0.0 if self.soc is None else (0.5 * (previous + e) - self.soc["mean"]) / self.soc["std"]
        c = step / self.dt
        v = self.v0 + c / self.c_std
        mirror = 2 * self.v0 - v
        hinge = jnp.sqrt(c * c + DELTA**2) - DELTA
        g = self.a * hinge + 0.5 * (self.f.jax(v) + self.f.jax(mirror)) - self.f0
        if self.floor:
            tau = self.floor["softness"]
            g = tau * jnp.logaddexp(g / tau, self.floor["slope"] * hinge / tau) - tau * np.log(2.0)
        theta1 = jnp.sum(self.import_dt * plus - self.export_dt * minus)
        return self.rho * theta1 + self.w * jnp.sum(jnp.exp(self.log_a + self.kappa * y) + self.b * g)

    def omega(self, x):
        plus, minus = x[: self.steps], x[self.steps :]
        e = self.e0 + cp.cumsum(self.k_plus * plus - self.k_minus * minus)
        return [
            plus >= 0,
            minus >= 0,
            minus <= self.discharge_max,
            plus + minus <= self.p_max,
            e[:-1] >= self.e_min,
            e[:-1] <= self.e_max,
            e[-1] >= self.final[0],
            e[-1] <= self.final[1],
        ]

    def cone_program(self):
        x = cp.Variable(2 * self.steps)
        plus, minus = x[: self.steps], x[self.steps :]
        step = self.k_plus * plus - self.k_minus * minus
        e = self.e0 + cp.cumsum(step)
        previous = cp.hstack([np.array([self.e0]), e[:-1]])
        y = 0 if self.soc is None else (0.5 * (previous + e) - self.soc["mean"]) / self.soc["std"]
        c = step / self.dt
        v = self.v0 + c / self.c_std
        mirror = 2 * self.v0 - v
        throughput = cp.norm(cp.vstack([c, DELTA * np.ones(self.steps)]), 2, axis=0) - DELTA
        even = 0.5 * (self.f.cvxpy(v, self.steps) + self.f.cvxpy(mirror, self.steps))
        g = self.a * throughput + even - self.f0
        if self.floor:
            tau = self.floor["softness"]
            chord = self.floor["slope"] * throughput
            g = tau * cp.log_sum_exp(cp.vstack([g / tau, chord / tau]), axis=0) - tau * np.log(2.0)
        theta1 = cp.sum(cp.multiply(self.import_dt, plus) - cp.multiply(self.export_dt, minus))
        wear = cp.sum(cp.exp(self.log_a + self.kappa * y) + cp.multiply(self.b, g))
        return cp.Problem(cp.Minimize(self.rho * theta1 + self.w * wear), self.omega(x)), x


def median_ms(f, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--session", default="configs/session.toml")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--match-settings", action="store_true",
                        help="give Clarabel in Python v2g's settings (iterative refinement off; the "
                             "projection at v2g's tolerances) instead of Clarabel's defaults")
    args = parser.parse_args()

    model = v2g.Model.load(args.checkpoint)
    weights = model.export()

    def schedule(**options):
        return model.schedule(args.session, **options)

    first = schedule()
    with open(args.session, "rb") as f:
        session = tomllib.load(f)
    problem = Problem(weights, session, first)
    steps = problem.steps

    # Same J: v2g's schedule evaluated by the rebuild.
    x_v2g = np.concatenate([first["charge_kw"], first["discharge_kw"]])
    j = jax.jit(problem.j_jax)
    value_and_grad = jax.jit(jax.value_and_grad(problem.j_jax))
    j_rebuilt = float(j(x_v2g))

    # One projected-gradient iteration in Python: value and gradient, then the projection.
    target = cp.Parameter(2 * steps)
    z = cp.Variable(2 * steps)
    projection = cp.Problem(cp.Minimize(cp.sum_squares(z - target)), problem.omega(z))
    point = x_v2g + 0.5

    # v2g's settings: src/schedule/projection.rs with omega_qp.rs, and src/schedule/conic.rs.
    projection_settings = dict(iterative_refinement_enable=False, tol_gap_abs=1e-12,
                               tol_gap_rel=1e-12, tol_feas=1e-11) if args.match_settings else {}
    conic_settings = dict(iterative_refinement_enable=False) if args.match_settings else {}

    projection_solver_ms = []

    def python_iteration():
        value, grad = value_and_grad(point)
        grad.block_until_ready()
        target.value = point - 1.0 * np.asarray(grad)
        projection.solve(solver=cp.CLARABEL, **projection_settings)
        projection_solver_ms.append(projection.solver_stats.solve_time * 1e3)

    def cvxpy_exact():
        program, x = problem.cone_program()
        program.solve(solver=cp.CLARABEL, **conic_settings)
        return program

    python_iteration()  # jit compilation and CVXPY's first canonicalisation
    program = cvxpy_exact()
    # The two sides alternate, so that both see the machine in the same state.
    newton, fista, conic = [], [], []
    gradient_ms, iteration_ms, cvxpy_wall_ms, cvxpy_solver_ms = [], [], [], []
    for round in range(args.repeats):
        newton.append(schedule())
        gradient_ms.append(median_ms(lambda: value_and_grad(point)[1].block_until_ready(), 5))
        iteration_ms.append(median_ms(python_iteration, 3))
        if round % 5 == 0:
            fista.append(schedule(algorithm="fista"))
            conic.append(schedule(method="conic"))
            cvxpy_wall_ms.append(median_ms(cvxpy_exact, 1))
            cvxpy_solver_ms.append(program.solver_stats.solve_time * 1e3)
            program = cvxpy_exact()

    per_iteration = lambda r: r["solve_ms"] / max(r["iterations"], 1)
    figures = {
        "steps": steps,
        "j_v2g_eur": newton[0]["objective_eur"],
        "j_rebuilt_eur": j_rebuilt,
        "j_conic_v2g_eur": conic[0]["conic_objective_eur"],
        "j_cvxpy_eur": float(program.value),
        "python_gradient_ms": statistics.median(gradient_ms),
        "python_iteration_ms": statistics.median(iteration_ms),
        "python_projection_solver_ms": statistics.median(projection_solver_ms),
        "v2g_newton_iteration_ms": statistics.median(per_iteration(r) for r in newton),
        "v2g_newton_iterations": newton[0]["iterations"],
        "v2g_newton_solve_ms": statistics.median(r["solve_ms"] for r in newton),
        "v2g_fista_iteration_ms": statistics.median(per_iteration(r) for r in fista),
        "cvxpy_exact_wall_ms": statistics.median(cvxpy_wall_ms),
        "cvxpy_exact_solver_ms": statistics.median(cvxpy_solver_ms),
        "v2g_conic_solve_ms": statistics.median(r["conic_solve_ms"] for r in conic),
    }
    if args.json:
        print(json.dumps(figures))
        return
    f = figures
    print(f"session {args.session}, T = {steps}; same J: v2g {f['j_v2g_eur']:.9f} € = rebuilt {f['j_rebuilt_eur']:.9f} €; "
          f"optimum: v2g cone program {f['j_conic_v2g_eur']:.9f} €, CVXPY {f['j_cvxpy_eur']:.9f} €")
    rows = [
        ("one iteration", f"Newton {f['v2g_newton_iteration_ms']:.3f} ms, FISTA {f['v2g_fista_iteration_ms']:.3f} ms",
         f"{f['python_iteration_ms']:.3f} ms (gradient {f['python_gradient_ms']:.3f} ms, Clarabel {f['python_projection_solver_ms']:.3f} ms)",
         f"{f['python_iteration_ms'] / f['v2g_newton_iteration_ms']:.1f}x, {f['python_iteration_ms'] / f['v2g_fista_iteration_ms']:.1f}x"),
        ("exact problem", f"{f['v2g_conic_solve_ms']:.1f} ms", f"{f['cvxpy_exact_wall_ms']:.1f} ms (solver {f['cvxpy_exact_solver_ms']:.1f} ms)",
         f"{f['cvxpy_exact_wall_ms'] / f['v2g_conic_solve_ms']:.1f}x"),
        ("whole schedule", f"Newton {f['v2g_newton_solve_ms']:.2f} ms ({f['v2g_newton_iterations']} steps)", "—", "—"),
    ]
    print(f"{'measure':<16}{'v2g':<36}{'Python (JAX + CVXPY + Clarabel)':<60}ratio")
    for row in rows:
        print(f"{row[0]:<16}{row[1]:<36}{row[2]:<60}{row[3]}")


if __name__ == "__main__":
    main()
