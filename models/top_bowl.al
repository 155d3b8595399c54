% The paper's top (Shock and Vibration, 1995) rolling on the Top Secret bowl,
% eq. (46). The tip's centre R is at (Q1, Q2, H(Q1, Q2)); C1, D, E are 1-2-3
% rotations Q3, Q4, Q5 of the top from the fixed frame N (N3> up); the tip of
% radius R1 rolls at CP = R - R1*NV>, NV> the unit normal; the mass centre EO
% is R2 up the axis D3> from R. U3, U4, U5 are the angle rates; U1 = Q1' and
% U2 = Q2' follow from rolling. g, cm, s.
NEWTONIAN N
FRAMES C1, D
BODIES E
POINTS O, R, CP
MOTIONVARIABLES' Q{5}', U{5}'
CONSTANTS M+, G, R1+, R2, I1+, I3+
SPECIFIED TAU
SIMPROT(N, C1, 1, Q3)
SIMPROT(C1, D, 2, Q4)
SIMPROT(D, E, 3, Q5)
W_C1_N> = U3*N1>
W_D_C1> = U4*C12>
W_E_D> = U5*D3>
Q1' = U1
Q2' = U2
Q3' = U3
Q4' = U4
Q5' = U5
RR = SQRT(Q1^2 + Q2^2)
H = 0.0508 - 0.137381*RR + 0.119742*RR^2 - 0.038818*RR^3 + 0.004544*RR^4
HX = D(H, Q1)
HY = D(H, Q2)
NV> = (-HX*N1> - HY*N2> + N3>)/SQRT(1 + HX^2 + HY^2)
V_O_N> = 0>
P_O_R> = Q1*N1> + Q2*N2> + H*N3>
V_R_N> = DT(P_O_R>, N)
P_R_CP> = -R1*NV>
V2PTS(N, E, R, CP)
ROLL[1] = DOT(V_CP_N>, N1>)
ROLL[2] = DOT(V_CP_N>, N2>)
CONSTRAIN(ROLL[U1, U2])
P_R_EO> = R2*D3>
V2PTS(N, E, R, EO)
MASS E = M
INERTIA E, I1, I1, I3
GRAVITY(-G*N3>)
TORQUE_E> = TAU*D3>
ZERO = FR() + FRSTAR()
KANE()
ENERGY = KE() + M*G*DOT(P_O_R> + P_R_EO>, N3>)
OUTPUT ENERGY
% Table 1 and powered Case 3's start (spinning at 314 rad/s, tilted 0.05 rad)
INPUT M = 2.81, G = 981, R1 = 0.064, R2 = 0.71234, I1 = 0.583271, I3 = 0.856495
INPUT Q1 = 1.5, Q2 = 0, Q3 = 0.05, Q4 = 0, Q5 = 0, U3 = 0, U4 = 0, U5 = 314
INPUT TFINAL = 1, INTEGSTP = 0.01
