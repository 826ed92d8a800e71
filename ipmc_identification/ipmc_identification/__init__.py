"""Identification of an IPMC strip from its recordings (pure): calibration of Table 2.2
(calibration/), the mismatch diagnosis (diagnosis/), and the calibrate and diagnose CLIs
(cli/) around them."""
