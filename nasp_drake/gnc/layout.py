"""Layout of the G&C vectors the kernels read: every slot has a name here and nowhere else.

``G_*``: slots of the settings vector built by :func:`nasp_drake.gnc.settings.pack` (gains, limits, the
reference-trajectory nodes of a decision vector). ``C_*``: slots of the command/diagnostics vector passed
along the G&C chain (nasp_drake.gnc.chain). ``PHASE_*``: the latched flight phase. ``LAW_*``: values of the
G_CONTROL_LAW slot. The stage kernels read these integers as compile-time globals.
"""

from __future__ import annotations

import math

DEG = math.pi / 180.0

PHASE_ASCENT, PHASE_PULL_UP, PHASE_COAST = 0, 1, 2
PHASE_NAMES = ("ascent", "pull_up", "coast")

N_GAMMA_NODES = 6
N_ALPHA_NODES = 3

#: values of the G_CONTROL_LAW slot (GncSettings.control_law): the thesis-faithful laws of chapter 6, or the
#: robust pitch loop of nasp_drake.gnc.robust (hedged alpha INDI, q-scheduled gains, pull-up alpha
#: limiter, minimum-loss trim allocation). See docs/control_robustness.md.
CONTROL_LAWS = ("thesis", "robust")
LAW_THESIS, LAW_ROBUST = 0.0, 1.0

G_K_V = 0
G_K_GAMMA = 1
G_K_CHI = 2
G_K_BANK_1 = 3
G_K_ALPHA_1 = 4
G_K_BETA_1 = 5
G_K_BANK_2 = 6
G_K_ALPHA_2 = 7
G_K_BETA_2 = 8
G_K_P = 9
G_K_Q = 10
G_K_R = 11
G_NU_V_CAP = 12
G_Q_LIMIT = 13
G_HEAT_LIMIT = 14
G_PHI_MAX = 15
G_ALPHA_MIN = 16
G_ALPHA_MAX = 17
G_ELEVON_LIMIT = 18
G_RUDDER_LIMIT = 19
G_CANARD_LIMIT = 20
G_TVC_LIMIT = 21
G_MAX_STEP = 22
G_NU_GAMMA_WEIGHT = 23
G_H_PULL_UP = 24
G_H_CUTOFF = 25
G_HEADING_GUIDANCE = 26
G_TARGET_INCLINATION = 27
G_DELTA_I0 = 28
G_STEEPNESS = 29
G_X_HALF = 30
G_TARGET_SPEED = 31
G_CANARD_MACH = 32
G_CONTROL_LAW = 33
G_Q_SCHEDULE_REF = 34
G_GAIN_FLOOR = 35
G_ALPHA_ERROR_ASCENT = 36
G_ALPHA_ERROR_PULL_UP = 37
G_TVC_MARGIN = 38
G_ELEVON_TRIM_SHARE = 39
G_PULL_UP_SPEED_MIN = 40
G_ELEVON_TRIM_MAX = 41
G_BANK_LIMIT = 42
G_BANK_ERROR_MAX = 43
G_VERTEX_GUARD = 44
G_GAMMA_H = 45  # first slot after the scalar settings
G_GAMMA = G_GAMMA_H + N_GAMMA_NODES
G_GAMMA_D = G_GAMMA + N_GAMMA_NODES
G_ALPHA_H = G_GAMMA_D + N_GAMMA_NODES
G_ALPHA = G_ALPHA_H + N_ALPHA_NODES
G_ALPHA_D = G_ALPHA + N_ALPHA_NODES
G_SIZE = G_ALPHA_D + N_ALPHA_NODES

# command / diagnostics vector passed along the G&C chain
(C_PHASE, C_GAMMA_REF, C_HEADING_REF, C_ALPHA_CMD, C_BANK_CMD, C_BETA_CMD, C_P_CMD, C_Q_CMD, C_R_CMD,
 C_SPEED_MAX, C_NU_V, C_GAMMADOT0, C_CHIDOT0, C_ELEVON_TRIM, C_SIZE) = range(15)
