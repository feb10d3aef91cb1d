"""Linear models of the same compiled right-hand side that flies the vehicle: an aircraft's
Jacobians about its trim (``aircraft``) and their modes (``modes``), the identification of a
flown response (``identify``), a launcher's sampled TVC loop at one slice (``tvc_loop``) and the
slices along its ascent (``slices``)."""
