% The Whipple bicycle of the benchmark: Meijaard, Papadopoulos, Ruina and
% Schwab, "Linearized dynamics equations for the balance and steer of a
% bicycle: a benchmark and review", Proc. R. Soc. A 463 (2007) 1955-1982.
% The benchmark's axes: x forward, y right, z down, the origin O on the
% ground. A rear wheel R, a rear frame with rider B, a front handlebar and
% fork assembly H and a front wheel F, knife-edge wheels rolling without slip
% on flat level ground. The same system as kanegen's built-in `bicycle`
% (codegen/src/systems.rs), with the same state and names.
%
% Coordinates: the rear contact (X, Y); the rear frame's YAW about z, LEAN
% about the yawed x, PITCH about the leaned y (0 in the reference
% configuration); STEER of H relative to B about the steer axis (pointing
% down, tilted back by LAMBDA from the vertical); the wheels' rotations
% REAR_SPIN (relative to the leaned frame A) and FRONT_SPIN (relative to the
% steer frame HS). Independent speeds: LEAN_RATE, STEER_RATE and V, the rear
% contact's forward speed (the rear wheel's rolling is in the kinematic
% equations of X, Y and REAR_SPIN); YAW_RATE, FRONT_RATE and PITCH_RATE are
% dependent: the front wheel's lateral and longitudinal rolling and the time
% derivative of the configuration constraint (the front contact is on the
% ground, CONFIG[1]), whose dependent coordinate is PITCH. SI units.
NEWTONIAN N
FRAMES YF, A, BS, HS
BODIES R, B, H, F
POINTS O, S, FN
MOTIONVARIABLES' X', Y', YAW', LEAN', PITCH', STEER', REAR_SPIN', FRONT_SPIN'
MOTIONVARIABLES LEAN_RATE, STEER_RATE, V, YAW_RATE, PITCH_RATE, FRONT_RATE
% Table 1 (the signs: positive lengths, masses and moments of inertia; the
% mass centres above the ground, z < 0)
CONSTANTS W+, C, LAMBDA, G, RR+, MR+, IRXX+, IRYY+
CONSTANTS XB, ZB-, MB+, IBXX+, IBYY+, IBZZ+, IBXZ
CONSTANTS XH, ZH-, MH+, IHXX+, IHYY+, IHZZ+, IHXZ
CONSTANTS RF+, MF+, IFXX+, IFYY+
SPECIFIED T_PHI, T_DELTA

% orientations: yaw YF, lean A (the rear wheel's plane), pitch B (the rear
% frame), BS with its 3 axis along the steer axis, steer HS, and H, the
% front assembly, aligned with B when STEER = 0
SIMPROT(N, YF, 3, YAW)
SIMPROT(YF, A, 1, LEAN)
SIMPROT(A, B, 2, PITCH)
SIMPROT(B, BS, 2, LAMBDA)
SIMPROT(BS, HS, 3, STEER)
SIMPROT(HS, H, 2, -LAMBDA)
SIMPROT(A, R, 2, REAR_SPIN)
SIMPROT(HS, F, 2, FRONT_SPIN)

% kinematic equations: the rear wheel rolls (its contact moves along YF1>
% at V, and it turns backwards about A2> at V/RR)
X' = V*COS(YAW)
Y' = V*SIN(YAW)
YAW' = YAW_RATE
LEAN' = LEAN_RATE
PITCH' = PITCH_RATE
STEER' = STEER_RATE
REAR_SPIN' = -V/RR
FRONT_SPIN' = FRONT_RATE

% the geometry in the reference configuration: the steer axis meets the
% ground at (W + C, 0, 0); S is the foot of the perpendicular from the front
% wheel centre (W, 0, -RF) onto it, at a distance TS along the axis
TS = -(C*SIN(LAMBDA) + RF*COS(LAMBDA))
SX = W + C + TS*SIN(LAMBDA)
SZ = TS*COS(LAMBDA)

% positions
P_O_RO> = X*N1> + Y*N2> - RR*A3>
P_RO_BO> = XB*B1> + (ZB + RR)*B3>
P_RO_S> = SX*B1> + (SZ + RR)*B3>
P_S_HO> = (XH - SX)*H1> + (ZH - SZ)*H3>
P_S_FO> = -(C + TS*SIN(LAMBDA))*H1> - (RF + SZ)*H3>
% the front contact: from the wheel's centre, RF along the direction in the
% wheel's plane nearest to down
P_FO_FN> = RF*UNITVEC(N3> - DOT(N3>, HS2>)*HS2>)

% velocities
V_O_N> = 0>
V_RO_N> = DT(P_O_RO>, N)
V2PTS(N, B, RO, BO)
V2PTS(N, B, RO, S)
V2PTS(N, H, S, HO)
V2PTS(N, H, S, FO)
% the front wheel's material point at the contact
V2PTS(N, F, FO, FN)

% the front wheel touches the ground, and rolls without slip
CONFIG[1] = DOT(P_O_FN>, N3>)
DEPENDENT[1] = DOT(V_FN_N>, YF2>)
DEPENDENT[2] = DOT(V_FN_N>, YF1>)
DEPENDENT[3] = DT(CONFIG[1])
CONSTRAIN(DEPENDENT[YAW_RATE, FRONT_RATE, PITCH_RATE])

% mass and inertia (about the mass centres; the rear frame's and the front
% assembly's on their axes, which are the global axes in the reference
% configuration)
MASS R = MR, B = MB, H = MH, F = MF
INERTIA R, IRXX, IRYY, IRXX
INERTIA B, IBXX, IBYY, IBZZ, 0, 0, IBXZ
INERTIA H, IHXX, IHYY, IHZZ, 0, 0, IHXZ
INERTIA F, IFXX, IFYY, IFXX

% loads: gravity (z down); a lean torque on the rear frame about the yawed x
% axis (its reaction on the ground); a steer torque on H from B
GRAVITY(G*N3>)
TORQUE_B> = T_PHI*YF1>
TORQUE_B_H> = T_DELTA*HS3>

ZERO = FR() + FRSTAR()
KANE()

% kinetic plus gravitational potential energy (z = 0 at the ground, z down)
HEIGHTS = MR*DOT(P_O_RO>, N3>) + MB*DOT(P_O_BO>, N3>) + MH*DOT(P_O_HO>, N3>) + MF*DOT(P_O_FO>, N3>)
ENERGY = KE() - G*HEIGHTS
OUTPUT ENERGY

% Table 1 of the benchmark (LAMBDA = pi/10)
INPUT W = 1.02, C = 0.08, LAMBDA = 18 DEG, G = 9.81
INPUT RR = 0.3, MR = 2, IRXX = 0.0603, IRYY = 0.12
INPUT XB = 0.3, ZB = -0.9, MB = 85, IBXX = 9.2, IBYY = 11, IBZZ = 2.8, IBXZ = 2.4
INPUT XH = 0.9, ZH = -0.7, MH = 4, IHXX = 0.05892, IHYY = 0.06, IHZZ = 0.00708, IHXZ = -0.00756
INPUT RF = 0.35, MF = 3, IFXX = 0.1405, IFYY = 0.28
% upright, rolling forward at 5 m/s (between the weave and capsize speeds:
% self-stable), with a small lean
INPUT LEAN = 0.01, V = 5, TFINAL = 5, INTEGSTP = 0.01
