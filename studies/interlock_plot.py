"""The figure of studies/interlock_claims.py (plotting kept apart from the study's numerics).  Run alone it
redraws the figure from studies/output/interlock_claims.json."""

import json
from pathlib import Path

import numpy as np

from eqopt.plot import _finish, new_figure


def plot(res, path):
    fig = new_figure(11, 7.5)
    ax = [fig.add_subplot(2, 2, k) for k in (1, 2, 3, 4)]
    for c, s in zip(("C0", "C3"), res["scaling"]):
        tag = f"h/g {s['ratio']}"
        Ns = [r["N"] for r in s["per_N"]]
        for r in s["per_N"]:
            nu = [m["nu_min"] for m in r["members"]]
            ax[0].scatter(np.full(len(nu), r["N"]) * (0.97 if c == "C0" else 1.03), nu, s=6, color=c, alpha=0.4)
            oth = [o["nu_min"] for o in r["others"]]
            ax[0].scatter(np.full(len(oth), r["N"]), oth, s=22, marker="x", color=c)
        ax[0].plot(Ns, [r["stats"]["nu_min_median"] for r in s["per_N"]], color=c, label=f"{tag}: family members")
        ax[0].plot(Ns, [r["tracked_nu_min"] for r in s["per_N"]], color=c, ls="--", label=f"{tag}: tracked member")
        for r, ls in zip(s["per_N"], ("-", "--", "-.", ":")):
            m = sorted(r["members"], key=lambda m: m["position"])
            ax[1].plot([x["position"] for x in m], [x["energy"] for x in m], ls=ls, marker=".", ms=3, color=c,
                       lw=0.8, label=f"{tag}, N = {r['N']}")
        for r, mk in zip(s["per_N"], ("o", "s", "^", "D")):
            good = [b for b in r["barriers"] if b["ok"] and b["largest_jump_links"] < 0.5]
            ax[2].scatter([b["position"] for b in good], [b["step"] * r["N"] for b in good], marker=mk, s=12,
                          facecolors="none", edgecolors=c, label=f"{tag}, N = {r['N']}: step x N")
            ax[2].scatter([b["position"] for b in good], [b["climb"] * r["N"] for b in good], marker=mk, s=12,
                          color=c, label=f"{tag}, N = {r['N']}: climb x N")
    ax[0].set_xscale("log")
    ax[0].set_xlabel("N (links)", fontsize=8)
    ax[2].set_xlabel("neighbour pair's contact block position (arc length / x0)", fontsize=8)
    ax[0].set_ylabel("smallest nu = lambda_min K/m (bead linearisation's frequency^2)", fontsize=7)
    ax[0].set_title("family members' smallest eigenvalue (x: stable states outside families)", fontsize=8)
    ax[1].set_xlabel("contact block centre along the string (arc length / x0)", fontsize=8)
    ax[1].set_ylabel("energy / (q x0^2)", fontsize=8)
    ax[1].set_title("energy along each shift family: one curve as N grows", fontsize=8)
    ax[2].set_ylabel("energy x N / (q x0^2)", fontsize=8)
    ax[2].set_title("energy step between neighbours (open) and climb out of the higher (filled), times N",
                    fontsize=8)
    fs = res["flow_summary"]
    labels, vals = [], []
    for kind in ("node", "tangent"):
        for g in ("interlock_held", "others"):
            for what in ("flow", "beads"):
                key = f"flow_agrees_{kind}" if what == "flow" else f"beads_agree_{kind}"
                got, of = (int(x) for x in fs[key][g].split(" of "))
                labels.append(f"{what} {kind}\n{g.replace('_', '-')}")
                vals.append(got / max(of, 1))
                ax[3].text(len(vals) - 1, got / max(of, 1) + 0.02, f"{got}/{of}", ha="center", fontsize=6)
    ax[3].bar(range(len(vals)), vals, color=["C2" if "flow" in lb else "C7" for lb in labels])
    ax[3].set_xticks(range(len(vals)))
    ax[3].set_xticklabels(labels, fontsize=5)
    ax[3].set_ylabel("fraction of claims the 1e-3 x0 run agrees with", fontsize=7)
    ax[3].set_title("N = 30: hard-contact gradient flow (green) and the soft-contact beads (grey)", fontsize=8)
    for a in ax[:3]:
        a.legend(fontsize=5)
        a.tick_params(labelsize=7)
    fig.suptitle("interlock-held states: stable as N links with hard contact, sliding for the string", fontsize=9)
    fig.subplots_adjust(hspace=0.35, wspace=0.25, left=0.07, right=0.98, top=0.93, bottom=0.09)
    return _finish(fig, path)


if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "output"
    plot(json.loads((out / "interlock_claims.json").read_text()), out / "interlock_claims.png")
