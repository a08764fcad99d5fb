"""The numbers the study prints, exactly as printed: the reference values the reproduction compares against.

Aspelund, Mukherjee, Hellum, "Feedback-Induced Flutter Instability of a Flexible Beam in Fluid Flow".
These are published values, not results of this code: every one is compared in `comparison.csv`
with the value computed by the run. Strings keep the printed digits (the precision of the print
is part of the comparison). Each constant names the table, figure or section it comes from.
"""

BETA = "0.9822"                                                   # Sec. 4.3 (simulation parameter)
BETA_INV_SQRT = "1.0090"                                          # Sec. 6.3.1, footnote: beta^(-1/2)

# Table 1: the six cases, sign of c
TABLE1_SIGN = {1: "-", 2: "-", 3: "+", 4: "-", 5: "+", 6: "-"}
# Sec. 5.4-5.6, first sentence of each: "with feedback gain c > 0" (5.4, 5.6) and "c < 0" (5.5);
# the section titles agree with Table 1, these sentences do not
TEXT_SIGN = {4: ("Sec. 5.4", "+"), 5: ("Sec. 5.5", "-"), 6: ("Sec. 5.6", "+")}

# Table 2: natural frequencies, Omega_0..Omega_10 (pinned), Omega_1..Omega_10 (cantilevered)
TABLE2_PINNED = ("0", "15.4", "50.0", "104", "178", "272", "386", "519", "672", "844", "1037")
TABLE2_CANTILEVER = ("3.52", "22.0", "61.7", "121", "200", "299", "417", "555", "713", "891")

# Sec. 4.3 and Fig. 2 (psfrag labels H, K; caption; text below Table 1 and above Table 2):
# flow limits at c = 0, the mode of the loss of stability and its frequency band
FLOW = {"pinned": {"u_e_cr": "8.99", "mode": "0-1", "band": "1"},
        "cantilever": {"u_e_cr": "18.12", "mode": "1", "band": "4"}}
# Sec. 5.1 and 5.2: c_cr drops to 0 for u_e >= u_e,cr "approximately 9" (case 1) and "18.1" (case 2)
FLOW_DROP = {1: "9", 2: "18.1"}

# Fig. 5 (psfrag labels and Sec. 5.2), case 2: (gamma, u_e) -> printed values
FIG5A = {(0.2, 8.87): {"mode": "3", "omega_cr": "29.4", "c_cr": "0.21"},
         (0.2, 8.93): {"mode": "1", "omega_cr": "29.4", "c_cr": "0.21"}}   # label G: one value for both
FIG5B = {(0.69, 10.6): {"mode": "9", "c_cr": "0.084"},
         (0.70, 10.6): {"mode": "8", "c_cr": "0.15"}}
# Sec. 5.2: "the large swath of frequency band Pi_3 originating from gamma in [0.18, 0.24] at u_e = 0.1"
SWATH = {"case": 2, "u_e": 0.1, "gamma": (0.18, 0.24), "band": "3"}

# Fig. 9 (psfrag labels E, K; caption; Sec. 5.3 and 5.5 say both lose stability in the 0-th mode),
# u_e = 5.0, gamma = 0.85
FIG9 = {3: {"omega_cr": ("3.94",), "c_cr": "2.28", "mode": "0"},
        5: {"omega_cr": ("23.20", "23.30"), "c_cr": "29.16", "mode": "0"}}   # label 23.20, caption 23.30
FIG9_POINT = (0.85, 5.0)                                          # gamma, u_e

# Sec. 5.4: the "island" of high frequency at u_e ~ 9, gamma ~ 0.85 of case 4 is the k = 9 mode
ISLAND = {"case": 4, "gamma": 0.85, "u_e": 9.0, "mode": "9"}

# Table 3 (and the remarks of Sec. 5.2-5.6): order of magnitude of |c_cr|
TABLE3 = {("moment", "curvature"): "1.0", ("moment", "slope"): "10", ("moment", "displacement"): "100",
          ("angle", "curvature"): "0.1", ("angle", "slope"): "1.0", ("angle", "displacement"): "10"}
# Sec. 5.6 remark: angle -> moment and curvature -> slope -> displacement each raise c_cr "by one
# order of magnitude on average"
ORDER_STEP = "10"

# Table 4: Case 6, points 1-3: u_e, gamma -> c_cr, Omega_cr, eta, k_bar, PSF, Omega/k_bar, eta*
TABLE_COLUMNS = ("c_cr", "omega_cr", "eta", "k_bar", "psf", "wave_speed", "eta_star")
TABLE4 = {(6, 3.2, 0.30): ("9.78", "193.1", "0.514", "13.40", "0.074", "14.41", "0.611"),
          (6, 3.2, 0.90): ("3.65", "24.0", "0.701", "3.24", "0.403", "7.40", "0.716"),
          (6, 12.4, 0.30): ("11.25", "258.1", "0.751", "11.11", "0.505", "23.23", "0.767")}
# Table 5: Cases 1, 2, 4 at u_e = 6.9
TABLE5 = {(1, 6.9, 0.30): ("1.46", "152.8", "0.720", "9.51", "0.318", "16.073", "0.715"),
          (2, 6.9, 0.11): ("0.11", "152.2", "0.723", "9.47", "0.318", "16.074", "0.715"),
          (4, 6.9, 0.92): ("1.24", "145.7", "0.746", "9.06", "0.324", "16.079", "0.715")}
# Sec. 6.3.2: the frequencies of cases 1 and 2 "differ by only 0.4 %"; case 4's is "4.5 % lower"
TABLE5_SPREAD = {"cases 1-2": "0.4", "case 4 lower": "4.5"}

# Fig. 12: phase plot, case 6 at u_e = 3.4, gamma = 0.9 (no value printed)
FIG12_POINT = (6, 3.4, 0.90)
