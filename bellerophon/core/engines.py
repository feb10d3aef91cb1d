"""Aircraft engines: thrust along body x at each engine's position, and its moment about the CG.

Models (docs/model.md §16.3), per engine, from the engine's throttle position τ ∈ [0, 1]:

``ENGINE_CONSTANT`` — T = τ T_max (the 747 write-up's constant thrust, Nelson's data carry no
    thrust model).
``ENGINE_RCAM`` — the GARTEUR RCAM engine, T = δ_th m g with the throttle lever δ_th in rad,
    m = 120 000 kg and g = 9.81 m/s² (the model's definition, not the vehicle's mass); the lever
    travels 0–10°, so δ_th = τ · 10° (the RCAM's limits 0.5–10° are τ = 0.05–1).
``ENGINE_PROPELLER`` — a shaft-power engine driving a propeller, ideal momentum (actuator-disk)
    theory with an efficiency. Shaft power P = τ P_max min(1, ρ/ρ_r)^n: a flat-rated turboprop
    holds its rated power up to the altitude where the standard-day density is ρ_r (its torque
    limit binds below it), and above it the power lapses with the density to the exponent n
    (n = 0: no lapse at any altitude). The disk absorbs η P,
    disk area A = πD²/4. With V the air-relative speed along the propeller axis (body x, u_b,
    taken as 0 when negative: reverse flow is outside the model), the induced velocity v_i is the
    one positive real root of the momentum-theory cubic

        v_i³ + 2V v_i² + V² v_i − η P/(2ρA) = 0        (v_i (V + v_i)² = k,  k = η P/(2ρA))

    and the thrust T = 2ρA v_i (V + v_i) (so that T (V + v_i) = η P). The root: Newton's method
    on g(v) = v (V + v)² − k from v0 = min(k^(1/3), k/V²); both bound the root from above
    (g(v0) ≥ 0), and g is increasing and convex for v ≥ 0, so the iterates fall monotonically to
    it — no cancellation when v_i ≪ V, exact at V = 0 (v_i = k^(1/3), T = 2ρA v_i²); at
    V ≫ v_i, T → η P/V.

The moment about the CG is Σ r_k × F_k with r_k the engine's position from the CG, body axes.

Fuel flow (the optional [fuel] table): ṁ_f = TSFC · T for the thrust engines, PSFC · P (shaft
power) for the propeller engines; the aircraft's mass falls by it until the usable fuel is gone.
"""
import math

from ._jit import njit
from .model_ids import ENGINE_MODELS, ENGINE_PROPELLER, ENGINE_RCAM

MODELS = ENGINE_MODELS

RCAM_THRUST_PER_RAD = 120000.0 * 9.81      # N per rad of throttle lever
RCAM_LEVER_TRAVEL = 10.0 * math.pi / 180.0  # rad at τ = 1
NEWTON_MAX_STEPS = 60                       # the iteration stops at a relative step of 1e-15 (< 10 in practice)


@njit
def induced_velocity(k, speed):
    """The positive root v [m/s] of v (V + v)² = k (k = ηP/(2ρA) [m³/s³], V = ``speed`` ≥ 0)."""
    if k <= 0.0:
        return 0.0
    v = k ** (1.0 / 3.0)
    if speed <= 0.0:
        return v
    v = min(v, k / (speed * speed))
    for _ in range(NEWTON_MAX_STEPS):
        w = speed + v
        g = v * w * w - k
        step = g / (w * (w + 2.0 * v))          # g'(v) = (V + v)(V + 3v)
        v -= step
        if step <= 1e-15 * v:
            break
    return v


@njit
def shaft_power(throttle, density, engine):
    """Shaft power [W] of a flat-rated engine: τ P_max min(1, ρ/ρ_r)^n (module docstring)."""
    power = throttle * engine.power_max
    if engine.power_lapse != 0.0 and density < engine.rated_density:
        power *= (density / engine.rated_density) ** engine.power_lapse
    return power


@njit
def propeller(throttle, density, speed, engine):
    """(momentum-theory thrust [N], shaft power [W]) of one propeller engine (module docstring,
    ``ENGINE_PROPELLER``)."""
    if throttle <= 0.0 or density <= 0.0:
        return 0.0, 0.0
    power = shaft_power(throttle, density, engine)
    area = 0.25 * math.pi * engine.prop_diameter * engine.prop_diameter
    v_axial = max(speed, 0.0)
    v_i = induced_velocity(power * engine.efficiency / (2.0 * density * area), v_axial)
    return 2.0 * density * area * v_i * (v_axial + v_i), power


@njit
def engine_output(throttle, engine, density, speed):
    """(thrust [N], fuel flow [kg/s]) of one engine at the throttle position ``throttle`` [-], air
    density [kg/m³] and air-relative speed along body x [m/s] (the last two used by the propeller
    only). Fuel flow: PSFC · shaft power (propeller), TSFC · thrust (the others)."""
    if engine.model == ENGINE_PROPELLER:
        thrust, power = propeller(throttle, density, speed, engine)
        return thrust, engine.psfc * power
    if engine.model == ENGINE_RCAM:
        thrust = throttle * RCAM_LEVER_TRAVEL * RCAM_THRUST_PER_RAD
    else:
        thrust = throttle * engine.thrust_max
    return thrust, engine.tsfc * thrust


@njit
def engines_force_moment_b(throttles, engines, density, speed):
    """(force_b, moment_b about the CG, total thrust, total fuel flow [kg/s]) of every engine;
    ``throttles`` per engine, ``density`` [kg/m³] and ``speed`` [m/s], the air-relative velocity
    along body x (u_b)."""
    fx, mx, my, mz, total, flow = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(len(engines)):
        thrust, fuel = engine_output(throttles[k], engines[k], density, speed)
        rx, ry, rz = engines[k].position
        fx += thrust
        my += rz * thrust          # r × (T, 0, 0) = (0, r_z T, −r_y T)
        mz -= ry * thrust
        total += thrust
        flow += fuel
    return (fx, 0.0, 0.0), (mx, my, mz), total, flow
