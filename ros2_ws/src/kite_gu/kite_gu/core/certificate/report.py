"""The readable table of :func:`kite_gu.core.certificate.certify`'s result
(:func:`format_report`).
"""

from __future__ import annotations

from typing import Any


def _yes(flag: bool) -> str:
    return "yes" if flag else "NO"


def format_report(cert: dict[str, Any]) -> str:
    """A readable table of :func:`certify`'s result."""
    m = cert["measurement"]
    g = m["grid"]
    e, va = cert["elevation"], cert["velocity_angle"]
    if g["speeds"] == "schedule":
        reel = (
            "reel-in at the speeds the schedule flies for requested {:g}-{:g} m/s (up to {} "
            "per point)".format(g["requested_speed_min"], g["reel_in_speed_max"], g["n_speeds"])
        )
    else:
        reel = "reel-in {:g} m/s up to min({:g} m/s, the schedule's limit), {} per point".format(
            g["reel_in_speed_min"], g["reel_in_speed_max"], g["n_speeds"]
        )
    lines = [
        "Robust stability of the retraction loops (eqn:QuadStabCrit)",
        "",
        "Box: wind at the wing {:g}-{:g} m/s ({} speeds), line {:g}-{:g} m ({} lengths), "
        "{} [speeds = {}]".format(
            g["wind_speeds"][0],
            g["wind_speeds"][-1],
            len(g["wind_speeds"]),
            g["lengths"][0],
            g["lengths"][-1],
            len(g["lengths"]),
            reel,
            g["speeds"],
        ),
        f"     static positions at theta_ref = {cert['theta_ref']:g} rad: {m['n_points']} "
        f"(grid points without one: {len(m['missing'])})",
        "",
    ]

    def ext(name: str, key: str, fmt: str = ".3f", unit: str = "") -> str:
        x = m[key]

        def at(w: dict[str, float]) -> str:
            return (
                f"W={w['wind_speed']:g}, r={w['r']:g}, v={w['reel_in_speed']:.2f}, "
                f"phi-phi_W={w['phi_rel']:.2f}"
            )

        return (
            f"  {name:<22} {x['min']:{fmt}} .. {x['max']:{fmt}} {unit:<11} "
            f"min at {at(x['min_at'])}; max at {at(x['max_at'])}"
        )

    lines += [
        "Measured on the nonlinear model (static positions):",
        ext("rho = C / C_hat", "rho"),
        ext("C [1/(m s^2)]", "c_theta", ".4f"),
        ext("C_hat [1/(m s^2)]", "c_hat", ".4f"),
        ext("stiffness / Prop. 1", "stiffness_ratio", ".2f"),
        ext("|W_a^p| [m/s]", "tangent_wind", ".2f"),
        ext("K, wing mass", "k_wing", ".3f", "[1/(m s)]"),
        ext("K, inertia m_i(r)", "k_inertia", ".3f", "[1/(m s)]"),
        "",
    ]
    rows = [("controller", "elevation", "velocity angle")]
    if e["schedule"] == "scheduled":
        eg = f"kappa = {e['gains']['kappa']}, kappa_i = {e['gains']['kappa_i']:g}"
        ebox = "rho {:.3f}..{:.3f}".format(m["rho"]["min"], m["rho"]["max"])
    else:
        eg = f"k = {e['gains']['k']} (fixed), kappa_i = {e['gains']['kappa_i']:g}"
        ebox = "C r from the equilibria"
    vg = f"K_c = {va['gains']['k_c']:g}, K_theta = {va['gains']['k_theta']:g}"
    vbox = "K {:.3f}..{:.3f}, |W_a^p|/r {:.4f}..{:.4f}".format(
        *m["steering_gain"], *m["tangent_wind_over_r"]
    )
    v_lo, v_hi = m["reel_in_speeds"]
    rbox = f"r {g['lengths'][0]:g}..{g['lengths'][-1]:g} m, v {v_lo:.2f}..{v_hi:.2f} m/s"
    rows += [
        (
            "flown",
            "yes" if cert["controller"] == "elevation" else "no",
            "yes" if cert["controller"] == "velocity_angle" else "no",
        ),
        ("gains", eg, vg),
        ("box", f"{rbox}, {ebox}", vbox),
        (
            "vertices / states",
            f"{e['n_vertices']} / {e['n_states']}",
            f"{va['n_vertices']} / {va['n_states']}",
        ),
        ("all vertices Hurwitz", _yes(e["all_hurwitz"]), _yes(va["all_hurwitz"])),
        (
            "max spectral abscissa",
            f"{max(e['spectral_abscissa']):.4f} 1/s",
            f"{max(va['spectral_abscissa']):.4f} 1/s",
        ),
        ("certified (feasible)", _yes(e["feasible"]), _yes(va["feasible"])),
        ("LMI margin t", f"{e['margin']:.3e}", f"{va['margin']:.3e}"),
        ("decay rate", f"{e['decay_rate']:.4f} 1/s", f"{va['decay_rate']:.4f} 1/s"),
    ]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for r in rows:
        lines.append(f"  {r[0]:<{w0}}  {r[1]:<{w1}}  {r[2]}")
    for name, c in (("elevation", e), ("velocity angle", va)):
        lines.append("")
        lines.append(f"{name}: limiting vertices ({c['limiting_reason']}):")
        for i in c["limiting"]:
            v = c["vertices"][i]
            lines.append(f"  #{i}: {v['label']}; abscissa {v['spectral_abscissa']:.4f} 1/s")
        if not c["limiting"]:
            lines.append("  (none singled out)")
    if "rho_floor" in e:
        f = e["rho_floor"]
        n_below = len(e["points_below_rho_floor"])
        lines += [
            "",
            f"elevation: certified down to rho = {f:.3f} with the rest of the box kept; "
            f"{n_below} of {m['n_points']} measured points lie below it",
        ]
        for w in e["points_below_rho_floor"][:8]:
            lines.append(
                f"  W={w['wind_speed']:g} m/s, r={w['r']:g} m, v={w['reel_in_speed']:.2f} m/s, "
                f"phi-phi_W={w['phi_rel']:.2f} rad: rho={w['rho']:.3f}"
            )
        if n_below > 8:
            lines.append(f"  ... and {n_below - 8} more")
    lines += ["", "elevation, two-axis linearization of the nonlinear model with the flown law:"]
    for key, what in (
        ("nonlinear_check", "feed-forward held"),
        ("nonlinear_check_feedforward", "feed-forward on the low-passed force"),
    ):
        if key not in e:
            continue
        nl = e[key]
        lines.append(
            f"  {what}: {nl['n_unstable']} of {nl['n_points']} points unstable, largest "
            f"abscissa {nl['max_spectral_abscissa']:.4f} 1/s at W={nl['at']['wind_speed']:g} m/s, "
            f"r={nl['at']['r']:g} m, v={nl['at']['reel_in_speed']:.2f} m/s"
        )
        if nl["unstable_at"]:
            winds = sorted({u["wind_speed"] for u in nl["unstable_at"]})
            lines.append(f"    unstable points at W = {', '.join(f'{x:g}' for x in winds)} m/s")
    lines += ["", f"both certificates hold: {_yes(cert['certified'])}"]
    return "\n".join(lines)
