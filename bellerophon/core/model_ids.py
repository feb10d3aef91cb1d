"""The selectable models' names and the integer ids the compiled layer dispatches on.

Data only, no numba: the vehicle-file schema reads the names without starting the compiler (a
campaign's parent process never flies), and the compiled modules take their ids from here.
"""
ATMOSPHERE_COESA_MATLAB = 0
ATMOSPHERE_USSA1976 = 1
ATMOSPHERE_MODELS = {"coesa_matlab": ATMOSPHERE_COESA_MATLAB, "ussa1976": ATMOSPHERE_USSA1976}

GRAVITY_NONE = 0
GRAVITY_POINT = 1
GRAVITY_J2 = 2
GRAVITY_NORMAL = 3      # flat Earth only: WGS84 normal gravity, down (gravitation + centrifugal)
GRAVITY_CONSTANT = 4    # flat Earth only: Environment.gravity_fixed, down
GRAVITY_MODELS = {"none": GRAVITY_NONE, "point": GRAVITY_POINT, "j2": GRAVITY_J2,
                  "wgs84_normal": GRAVITY_NORMAL, "constant": GRAVITY_CONSTANT}
ROUND_EARTH_GRAVITY = ("point", "j2", "none")                # the models a round (WGS84) Earth accepts
FLAT_EARTH_GRAVITY = ("wgs84_normal", "constant", "none")     # the models a flat Earth accepts

AERO_DERIVATIVES = 0
AERO_RCAM = 1
AERO_MODELS = {"stability_derivatives": AERO_DERIVATIVES, "rcam": AERO_RCAM}

ENGINE_CONSTANT = 0
ENGINE_RCAM = 1
ENGINE_PROPELLER = 2
ENGINE_MODELS = {"constant_thrust": ENGINE_CONSTANT, "rcam": ENGINE_RCAM, "propeller": ENGINE_PROPELLER}
