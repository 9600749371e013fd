"""The hover explanation of every control of the explorer (one table: the controls and the picker read it)."""
from __future__ import annotations


#: hover explanations (every control has one)
HINTS = {
    "scenario": "A rig of the paper (Tables 1-4): sets every parameter below to the scenario's values.",
    "material": "The link's material. The paper keeps the steel section: EI scales with E (EI = 0.1775 N m^2 x E/207 GPa).",
    "E": "Young's modulus of a custom material [GPa]; EI scales with it.",
    "density": "Density of a custom material [kg/m^3]; used only with 'scale rho with density'.",
    "scale_rho": "Off: the paper's choice (only EI changes with the material). On: rho scales with the density too.",
    "cables": "The two cables from the hub bar (+-D) to the tip. Off: the bare flexible link.",
    "k": ("Axial stiffness of each cable [N/m]: the stiffer, the higher the first frequencies (chi grows). Type a "
          "value beyond the slider's end: its range grows."),
    "D": "Half-length of the hub bar [m]: the cables' anchors sit at y = +-D.",
    "mp": "Payload mass at the tip [kg] (Mp = mp/(rho L)).",
    "Jp": "Payload rotary inertia about its centre [kg m^2] (Gamma_p = Jp/(rho L^3)).",
    "T0": "Pretension of both cables [N]: it compresses the link, which buckles at the value shown below.",
    "clamped": "Ticked: the link is clamped to the hub. Unticked: a rotational hub spring k_hub.",
    "khub": "Stiffness of the hub's rotational spring, log10 [N m/rad].",
    "e": "Offset of the payload's centre beyond the link's tip [m].",
    "zeta": "Modal damping ratio of the simulation (the scenario's value by default).",
    "point_mass": "A point mass on the link (a sensor, a clamp): issue 11's located effect.",
    "m_s": "Mass of the point on the link [g].",
    "J_s": "Rotary inertia of the point mass about its own centre [kg m^2] (a clamp's or a sensor's body).",
    "s_m": "Station of the point mass from the hub [m].",
    "hinge": "A rotational hinge in the link (a crack, a loose joint) of stiffness k_s.",
    "k_s": "Stiffness of the hinge, log10 [N m/rad]; very stiff = the intact link.",
    "s_k": "Station of the hinge from the hub [m] (0: the hub's compliance).",
    "show": "What the scene animates: the paper's manoeuvre (0 to 90 degrees in 1 s), a free vibration, or one mode shape.",
    "play": "Play or pause the animation.",
    "step": "Pause and advance by one frame (1/30 s of simulated time, or 1/30 of a mode's period).",
    "speed": "Speed of the animation; the manoeuvre and free vibration run in slow motion (the factor is shown).",
    "time": "Simulated time [s]: drag to scrub the animation (the status line and the scene show this time).",
    "compare": ("Keep the rig before your last change, drawn translucent beside the new one at the same time "
                "(manoeuvre and free vibration): pause, change k, and see both."),
    "amp": "Tip amplitude of the free vibration and the mode shapes [mm] (real, before magnification).",
    "auto_mag": "Ticked: the magnification is chosen so the largest drawn deflection is 15 % of L.",
    "mag": "Manual magnification of the deflection (used when 'automatic' is unticked).",
    "frame": "Point the camera at the rig (keeps the current view: top or oblique).",
    "top": "Look straight down: the planar motion seen true.",
    "oblique": "Look from 40 degrees above the plane.",
    "reset": "Every control back to the scenario tang2021-steel, the view framed, the animation playing.",
    "code": "The teacher code printed by `cablelink serve` (or set with --teacher-code).",
    "lead": "Lead the class with the teacher code: followers get your rig, play, pause and time.",
    "unlead": "Stop leading the class.",
    "follow": ("Follow the teacher: your rig, play, pause and time become the teacher's (your controls are locked; "
               "\"explore on my own\" at the top unlocks them)."),
    "follow_camera": "Also follow the teacher's camera.",
}

# ----------------------------------------------------------------------------- input shaping (issue 12)

HINTS.update({
    "shaper": ("Input shaping of the manoeuvre: the hub command convolved with impulses designed from this rig's "
               "frequencies and damping (ZV: zero vibration; ZVD: also robust to a frequency error; EI: extra "
               "insensitive). The shaped move is drawn solid, the unshaped one translucent beside it."),
    "shaper_modes": ("How many of the rig's modes the shaper cancels (one shaper per mode, convolved): each mode "
                     "adds its damped period or half of it to the move."),
    "shaper_tol": "EI only: the residual vibration allowed at the design frequency [%] (the robustness bought with it).",
})

# ----------------------------------------------------------------------------- the tap view (issue 21)

HINTS.update({
    "tap": ("Tap the rig: the link is released ringing in its first mode from the tip amplitude (View tab), the "
            "hub held, with this T0, k and damping; its frequency against its amplitude is drawn a cycle at a "
            "time as it decays. With T0 > 0 watch it change where the ringing passes the slack amplitude."),
})
