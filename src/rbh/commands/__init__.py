"""Sub-commands of the ``rbh`` command line.

Each module here defines ``add_parser(subparsers)``, which adds its command
and sets ``func(args) -> int`` as the parser default.  :data:`COMMANDS` is
the order in ``rbh --help``; :data:`INDEX` lets the command line list the
commands and pick one without importing every module.
"""

COMMANDS = [
    "paper",
    "static",
    "modal",
    "frf",
    "response",
    "speed",
    "bearing",
    "equations",
    "layer",
    "simulate_test",
    "estimate_frf",
    "fit",
    "simulate",
    "hbm",
    "modal_fit",
    "sweep",
    "uncertainty",
    "unbalance",
    "thermal",
    "design",
    "example",
    "report",
    "explore",
    "nonlinear_modes",
]

#: module -> (command, aliases, one-line help), exactly as the module's ``add_parser`` declares them: ``rbh --help``
#: lists the commands from here and ``rbh CMD`` imports only CMD's module (``rbh.cli.build_parser``).  A module
#: missing here still works (it is imported to build the parser); tests/test_startup.py checks every entry
#: against the module's own ``add_parser`` and names the entry to add or correct.
INDEX = {
    "paper": ("paper", (), "reproduce the source paper's study: Table 2, Figs. 2-4, report"),
    "static": ("static", (), "static equilibrium under the load Q"),
    "modal": ("modal", (), "natural frequencies, damping ratios and mode shapes"),
    "frf": ("frf", (), "frequency response between named DOFs"),
    "response": ("response", (), "steady-state response to the [[forcing]] harmonic forces"),
    "speed": ("speed", (), "separation margins of a running speed from the natural frequencies"),
    "bearing": ("bearing", (), "rolling-bearing contacts, load distribution and stiffness K_b"),
    "equations": ("equations", (), "equations of motion derived from the Lagrangian (eqs. 2-5)"),
    "layer": ("layer", (), "stiffness, damping, statics and material of the support layer"),
    "simulate_test": (
        "synth-test",
        ("simulate-test",),
        "synthetic shaker/hammer test through the model (CSV + UFF)",
    ),
    "estimate_frf": ("estimate-frf", (), "FRFs (H1/H2/Hv) and coherence from force/response time records"),
    "fit": ("fit", (), "fit physical parameters (k_pu, eta, k_b, c_b, ...) to measured FRFs"),
    "simulate": ("transient", ("simulate",), "time integration of the model with Hertzian bearing contacts"),
    "hbm": (
        "hbm",
        (),
        "nonlinear frequency response (bearing contacts with clearance) by harmonic balance and continuation",
    ),
    "modal_fit": ("modal-fit", (), "natural frequencies and damping from measured FRFs alone (LSCF)"),
    "sweep": ("sweep", (), "evaluate many variants (grid or paired): modes, FRF peaks, static strain"),
    "uncertainty": ("uncertainty", (), "propagate [uncertainty] distributions: quantiles, P(fail), Sobol indices"),
    "unbalance": ("unbalance", (), "unbalance response over speed: orbits, forces, critical speeds"),
    "thermal": ("thermal", (), "self-heating of the support layer at a running speed"),
    "design": ("design", (), "choose the insert: thickness, material, layer type under constraints"),
    "example": ("example", (), "write a built-in example config to edit (--list: what there is)"),
    "report": (
        "report",
        (),
        "one self-contained HTML report: parameters, equations, statics, modes, FRFs, transmissibility, layer, bearing",
    ),
    "explore": (
        "explore",
        (),
        "interactive design page (HTML): sliders for the layer and the speed, "
        "FRF, transmissibility and modes updated live",
    ),
    "nonlinear_modes": (
        "nonlinear-modes",
        (),
        "nonlinear modes: backbone curve, amplitude-dependent natural "
        "frequency and damping (extended periodic motion concept)",
    ),
}
