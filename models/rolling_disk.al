% Kane and Levinson's rolling disk: yaw Q1, lean Q2, spin Q3, contact (Q4, Q5)
NEWTONIAN N
FRAMES A, B
BODIES C
POINTS O, CP
MOTIONVARIABLES' Q{5}', U{5}'
CONSTANTS M+, G, R+
SIMPROT(N, A, 3, Q1)
SIMPROT(A, B, 1, Q2)
SIMPROT(B, C, 2, Q3)
W_A_N> = U1*N3>
W_B_A> = U2*A1>
W_C_B> = U3*B2>
Q1' = U1
Q2' = U2
Q3' = U3
Q4' = U4
Q5' = U5
V_O_N> = 0>
P_O_CO> = Q4*N1> + Q5*N2> + R*B3>
V_CO_N> = DT(P_O_CO>, N)
P_CO_CP> = -R*B3>
V2PTS(N, C, CO, CP)
ROLL[1] = DOT(V_CP_N>, N1>)
ROLL[2] = DOT(V_CP_N>, N2>)
CONSTRAIN(ROLL[U4, U5])
MASS C = M
INERTIA C, M*R^2/4, M*R^2/2, M*R^2/4
GRAVITY(-G*N3>)
ZERO = FR() + FRSTAR()
KANE()
INPUT M = 0.5, G = 9.81, R = 0.1
