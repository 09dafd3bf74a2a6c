"""The NLP's derivative functions for a structure with contact pairs, composed from its contact-free base.

Each new set of self-contact pairs is a new NLP structure (:mod:`eqopt.solvers.nlp`), and CasADi's ``nlpsol``
differentiates the whole NLP again for it: the gradient, the constraint Jacobian and the Hessian of the
Lagrangian with its sparsity colouring, over the energy and every link row, though only the pair rows changed.
The lazy self-contact loop and its pressure ramp ask for ~10 pair sets per cold g - h point, and that
differentiation was half its cost (measured at N = 400, 145 pairs: 257 ms per structure against 118 ms composed;
N = 100, 33 pairs: 83 ms against 48 ms).

Here the base (the same structure without pairs) is differentiated once (:func:`base_parts`, kept on the base's
compiled structure), each pair set's rows alone (a few entries per pair), and the functions IPOPT calls are
sums of the two (CasADi ``MX`` functions calling both), handed to ``nlpsol`` through its ``cache`` option, which
then differentiates nothing.  The Lagrangian is linear in the multipliers, so the sums are the same derivatives;
only the order of the floating-point additions differs (the iterates agreed to 6e-17 in the test of that
measurement).  The NLP's rows are ordered links, pairs, obstacles, user rows (:func:`eqopt.solvers.nlp._build`):
the pair rows and their multipliers sit between the base's link rows and its other rows.
"""

from __future__ import annotations

__all__ = ["base_parts", "composed"]


def base_parts(nlp: dict) -> dict:
    """The derivative functions of a contact-free structure's NLP (``x``, ``p``, ``f``, ``g``), by name."""
    import casadi as ca
    x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lf, lg = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    lag = lf * f + ca.dot(lg, g)
    return {
        "nlp_f": ca.Function("nlp_f", [x, p], [f], ["x", "p"], ["f"]),
        "nlp_grad_f": ca.Function("nlp_grad_f", [x, p], [f, ca.gradient(f, x)], ["x", "p"], ["f", "grad_f_x"]),
        "g": ca.Function("base_g", [x, p], [g]),
        "jac_g": ca.Function("base_jac_g", [x, p], [ca.jacobian(g, x)]),
        "grad": ca.Function("base_grad", [x, p, lf, lg], [ca.gradient(lag, x), ca.gradient(lag, p)]),
        "hess": ca.Function("base_hess", [x, p, lf, lg], [ca.triu(ca.hessian(lag, x)[0])]),
    }


def composed(base: dict, nlp: dict, n_links: int, n_pairs: int) -> dict:
    """``nlpsol``'s ``cache`` for the structure ``nlp`` whose rows ``n_links`` .. ``n_links + n_pairs`` are the pair
    rows and whose other rows, variables and parameters are those of ``base`` (:func:`base_parts`)."""
    import casadi as ca
    x, p, g = nlp["x"], nlp["p"], nlp["g"]
    a, b = n_links, n_links + n_pairs
    gp = g[a:b]
    lp = ca.SX.sym("lam_p", n_pairs)
    lag_p = ca.dot(lp, gp)
    pair_g = ca.Function("pair_g", [x, p], [gp])
    pair_jac = ca.Function("pair_jac", [x, p], [ca.jacobian(gp, x)])
    pair_grad = ca.Function("pair_grad", [x, p, lp], [ca.gradient(lag_p, x), ca.gradient(lag_p, p)])
    pair_hess = ca.Function("pair_hess", [x, p, lp], [ca.triu(ca.hessian(lag_p, x)[0])])

    X, P = ca.MX.sym("x", x.sparsity()), ca.MX.sym("p", p.sparsity())
    LF, LG = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
    lam_base, lam_pairs = ca.vertcat(LG[:a], LG[b:]), LG[a:b]
    gb = base["g"](X, P)
    G = ca.vertcat(gb[:a], pair_g(X, P), gb[a:])
    jb = base["jac_g"](X, P)
    J = ca.vertcat(jb[:a, :], pair_jac(X, P), jb[a:, :])
    gx_b, gp_b = base["grad"](X, P, LF, lam_base)
    gx_p, gp_p = pair_grad(X, P, lam_pairs)
    f = base["nlp_f"](X, P)
    H = base["hess"](X, P, LF, lam_base) + pair_hess(X, P, lam_pairs)
    ins, names = [X, P, LF, LG], ["x", "p", "lam_f", "lam_g"]
    return {
        "nlp_f": base["nlp_f"],
        "nlp_grad_f": base["nlp_grad_f"],
        "nlp_g": ca.Function("nlp_g", [X, P], [G], ["x", "p"], ["g"]),
        "nlp_jac_g": ca.Function("nlp_jac_g", [X, P], [G, J], ["x", "p"], ["g", "jac_g_x"]),
        "nlp_grad": ca.Function("nlp_grad", ins, [f, G, gx_b + gx_p, gp_b + gp_p], names,
                                ["f", "g", "grad_gamma_x", "grad_gamma_p"]),
        "nlp_hess_l": ca.Function("nlp_hess_l", ins, [H], names, ["triu_hess_gamma_x_x"]),
    }
