"""Configuration sections of the engine's own parts that the configuration (:mod:`trainer.config`)
holds: the servo controller's and the analysis figures'. They live here, at the bottom of
``trainer/``, so that the configuration imports no engine or study module (the layers contract
in ``pyproject.toml``); :mod:`trainer.engine.control` and :mod:`trainer.studies.analysis.params`
re-export them.
"""
from __future__ import annotations

from dataclasses import dataclass

#: The controller presets: Table A4.1 "1".."6", zn-p, zn-pi, fb-p, fb-pi (trainer.engine.control).
PRESET_NAMES = ("1", "2", "3", "4", "5", "6", "zn-p", "zn-pi", "fb-p", "fb-pi")


@dataclass
class ControlParams:
    """The servo-controller section of the configuration."""

    preset: str = "fb-pi"        # one of PRESET_NAMES (Table A4.1 "1".."6", zn-p, zn-pi, fb-p, fb-pi)
    inner_period: float = 1e-3   # s, period of the inner (pressure, velocity) loops of fb-* presets (DESIGN 4.5)
    anti_windup: bool = True     # conditional integration while the valve saturates
    E: float = 0.01              # m, sensor range E of (5.14) used for v_P, a_PI (Section 5.2)
    playback_period: float = 1e-3  # s, joint-space positional loop in playback (assumption: no Jacobian or
                                   # sensor to wait for; Table A4.1 presets keep their 5 ms; see playback_run)
    pressure_period: float = 0.0   # s, Table A4.1 presets: Δp re-read and u re-set every pressure_period
                                   # between positional samples (A4.1: "a cycle time of 0.5 ms is easily
                                   # obtained"); 0 = only at the positional sample (the literal reading)
    ct_scale: float = 1.0          # -, the unit in which Table A4.1's ct acts: ct·ct_scale per Pa of Δp (A4.1),
                                   # (A4.5); 1 = the printed Pa⁻¹ (identified set: see trainer/parameter_sets)

    def validate(self) -> None:
        if self.preset not in PRESET_NAMES:
            raise ValueError(f"unknown preset {self.preset!r} (known: {', '.join(PRESET_NAMES)})")
        if not self.inner_period > 0:
            raise ValueError("inner_period must be positive")
        if not self.playback_period > 0:
            raise ValueError("playback_period must be positive")
        if not self.E > 0:
            raise ValueError("E must be positive")
        if self.pressure_period < 0:
            raise ValueError("pressure_period must not be negative (0: at the positional sample)")
        if not self.ct_scale >= 0:
            raise ValueError("ct_scale must not be negative")


@dataclass
class AnalysisParams:
    """What ``analyze`` draws besides the models (``--set analysis.NAME=VALUE``). SI units.

    Section 6.3's example is a model of its own (servos "3 and 4" of a TR400 with a sensor
    offset a4 the real arm does not have), so its constants live here, not in ``arm``.
    """

    servo: int = 3                       # -, servo (2 or 3) of the 1-DOF figures 5.3, 5.4 (Fig. 7.3 model)
    q_first: tuple = (0.0, 0.0)          # rad, first configuration [q1, q2] of Figs. 8.1–8.4 (Sec. 8.1)
    q_second: tuple = (0.6, 0.0)         # rad, second configuration of Figs. 8.1–8.4 (Sec. 8.1)
    kp_scale: float = 1.0                # -, multiplies the preset's positional gains kp (Figs. 5.3, 5.4, 8.x)
    gain_sweep: float = 2.0              # -, Figs. 8.x trace the poles for kp from 0 to this × the preset's kp
    w_min: float = 0.1                   # rad/s, lowest frequency of the frequency plots
    w_max: float = 1e4                   # rad/s, highest frequency of the frequency plots
    omega0: float = 30.0                 # rad/s, ω0 of the example servos, Ω = ω0·I, 2Z = I (6.31)
    a3: float = 1.6                      # m, link length a3 of the example (Sec. 6.3)
    a4: float = 0.25                     # m, sensor offset a4 of the example (Sec. 6.3)
    b: float = 66e-3                     # m, coil distance b of J_Mp (6.30)
    k: float = 10e3                      # 1/m², weight k of the index L1 (6.28)
    E1: float = 0.01                     # m, translational range of the sensor (Sec. 6.3)
    E2: float = 0.3                      # rad, rotational range of the sensor (Sec. 6.3)
    S0: tuple = (15.0, 0.0, 0.0, 15.0)   # 1/s, S0 row by row, Ziegler–Nichols (6.38)
    S1: tuple = (10.0, 0.0, 60.0, 10.0)  # 1/s, S1 row by row, heuristic minimum of (6.35), (6.37)
    # Section 10.1's inversion errors depend on choices the seed does not print (assumptions; see
    # trainer/studies/inversion_choices.py, which also searches for the ones that reproduce its numbers)
    inv_newton_start: str = "c0"         # Newton (10.5) start: "c0" = K/(2 a1), the small-deviation c_r; "optimal"
    inv_newton_range: float = 0.010      # m, radial range of the Newton error: E = 1 cm (Sections 5, 8)
    inv_poly_weighting: str = "area"     # c_r (10.6) least squares weight: area (√e·|y|), position (|y|), sqrt (√e), uniform
    inv_poly_fit_radius: float = 0.0075  # m, disc the c_r polynomials are fitted on (about Table A5.1's grid)
    inv_poly_eval_radius: float = 0.0075  # m, disc their largest error is taken over

    def validate(self) -> None:
        if self.servo not in (2, 3):
            raise ValueError("servo must be 2 or 3 (the Fig. 7.3 model has servos 2 and 3)")
        for name in ("q_first", "q_second"):
            if len(getattr(self, name)) != 2:
                raise ValueError(f"{name} must be two angles [q1, q2] in rad")
        for name in ("S0", "S1"):
            if len(getattr(self, name)) != 4:
                raise ValueError(f"{name} must be four numbers, the 2×2 matrix row by row")
        if self.a4 < 0:
            raise ValueError("a4 must not be negative")
        for name in ("kp_scale", "gain_sweep", "w_min", "omega0", "a3", "b", "k", "E1", "E2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        if self.inv_newton_start not in ("c0", "optimal"):
            raise ValueError("inv_newton_start must be c0 or optimal")
        if self.inv_poly_weighting not in ("area", "position", "sqrt", "uniform"):
            raise ValueError("inv_poly_weighting must be area, position, sqrt or uniform")
        for name in ("inv_newton_range", "inv_poly_fit_radius", "inv_poly_eval_radius"):
            if not 0 < getattr(self, name) <= 0.012:
                raise ValueError(f"{name} must be in (0, 12 mm], the radial range a1 − a2")
        if not self.w_max > self.w_min:
            raise ValueError("w_max must be above w_min")
