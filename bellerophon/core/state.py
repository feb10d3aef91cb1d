"""Layouts shared by the compiled layer: state vector, held command, log and statistics columns.

This is the only module that knows index numbers; everything else uses these names.
"""
# --- continuous state x -------------------------------------------------------------------
R_ECI = 0        # [0:3]   position of the CG wrt the Earth's centre, ECI            [m]
V_ECI = 3        # [3:6]   inertial velocity of the CG, ECI                          [m/s]
Q_B2I = 6        # [6:10]  attitude quaternion body->ECI, Hamilton, scalar first
W_BI_B = 10      # [10:13] angular velocity of the body wrt ECI, body axes           [rad/s]
MASS = 13        # [13]    vehicle mass                                              [kg]
TVC_Y = 14       # [14]    nozzle deflection toward +y_b (Cartesian gimbal angle)    [rad]
TVC_Z = 15       # [15]    nozzle deflection toward +z_b                             [rad]
IMPULSE = 16     # [16]    integral of thrust over time (for the delivered Isp)       [N s]
N_STATE_LAUNCHER = 17   # a launcher's state ends here; the slots below are an aircraft's
CTRL = 17        # [17:22] aircraft servo positions: elevator, aileron, rudder [rad], throttle 1, 2 [-]
N_CTRL = 5
FLAT_LAT = 22    # [22]    flat Earth: geodetic latitude, integrated (§16.4)               [rad]
FLAT_LON = 23    # [23]    flat Earth: longitude, integrated                               [rad]
N_STATE = 24
# Flat Earth (aircraft, §16.4) reuses the first slots: R_ECI holds the NED position from the
# origin (north, east, down = −height), V_ECI the NED velocity, Q_B2I the body -> NED quaternion
# and W_BI_B the body rate wrt NED (the flat Earth is the inertial frame).

# --- flight-software outputs held between autopilot ticks (zero-order hold), and its memory ---
U_TVC_Y = 0      # commanded nozzle deflection toward +y_b [rad]
U_TVC_Z = 1      # commanded nozzle deflection toward +z_b [rad]
U_RCS = 2        # [2:5] RCS torque about the CG, body axes [N m]
U_INTEGRAL = 5   # [5:8] autopilot memory: integral of the error quaternion's vector part [s]
U_GUIDE_LAMBDA = 8       # [8:11]  closed-loop guidance memory (core/linear_tangent.py): λ, ECI
U_GUIDE_LAMBDA_DOT = 11  # [11:14] λ̇, ECI [1/s]
U_GUIDE_T_LAMBDA = 14    # [14]    t_λ [s]
U_GUIDE_STAGE = 15       # [15]    the stage this solution belongs to; 0: no solution held
U_GUIDE_T_SOLVED = 16    # [16]    time of that solution [s]
U_GUIDE_AIM_RADIUS = 17  # [17]    the radius this burn aims at [m] (chosen at its first tick)
U_GUIDE_AIM_STAGE = 18   # [18]    the stage that aim belongs to; 0: none
N_CMD = 19
U_CTRL = 0               # aircraft: [0:5] servo commands (pilot table + trim, within the limits)
U_HOLD_INTEGRAL = 5      # aircraft: [5] the altitude hold's ∫(h − h_ref) dt [m s]

# --- phase kinds and termination codes ------------------------------------------------------
COAST = 0
POWERED = 1
AIRCRAFT = 2     # an aircraft's flight: one phase, pilot inputs through servos

RUNNING = 0
PHASE_END = 1        # the phase reached its end time
IGNITION_EVENT = 2   # the apoapsis ignition condition was met at an autopilot tick
IMPACT = 3           # geodetic altitude below zero
LOSS_OF_CONTROL = 4  # attitude error above the limit
NON_FINITE = 5       # the state went NaN or infinite
SLICE_END = 6        # the call's step budget is spent: call fly_phase again from the returned tick
LOG_FULL = 7         # a history row is due and the log is full: grow it, call again

# --- flight statistics accumulated at every tick ------------------------------------------
S_MAX_QBAR = 0       # [Pa]
S_MAX_ALPHA = 1      # [rad] total angle of attack while qbar > QBAR_ALPHA_MIN
S_MAX_DELTA = 2      # [rad] nozzle nutation
S_SAT_TIME = 3       # [s]   time with the commanded nutation at its limit
S_MAX_ATT_ERR = 4    # [rad] pointing error of body x, powered flight
S_MAX_ALPHA_AIR = 5  # [rad] total angle of attack wherever the aerodynamics act (qbar > 0), coasts included
S_MAX_QBAR_ALPHA = 6  # [Pa rad] product qbar * alpha_t, the aerodynamic load indicator
N_STATS = 7
QBAR_ALPHA_MIN = 50.0  # Pa: below this the angle of attack is not meaningful for loads
