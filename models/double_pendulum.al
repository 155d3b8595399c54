% A double pendulum in a vertical plane, driven by a motor at the shoulder.
% Run it:  kanegen simulate --system models/double_pendulum.al --param T=0.5
NEWTONIAN N                   % the fixed frame: N1> down, N2> right
FRAMES A, B                   % the upper and the lower link
POINT O                       % the shoulder
PARTICLES P, R                % the elbow mass and the end mass
MOTIONVARIABLES' Q{2}', U{2}'
CONSTANTS L1+, L2+, M1+, M2+, G
SPECIFIED T                   % the motor's torque on the upper link
SIMPROT(N, A, 3, Q1)
SIMPROT(N, B, 3, Q2)          % both angles absolute, from N1>
W_A_N> = U1*N3>
W_B_N> = U2*N3>
P_O_P> = L1*A1>
P_P_R> = L2*B1>
V_O_N> = 0>
V2PTS(N, A, O, P)
V2PTS(N, B, P, R)
MASS P = M1, R = M2
Q1' = U1
Q2' = U2
GRAVITY(G*N1>)
TORQUE_A> = T*N3>
ZERO = FR() + FRSTAR()
KANE()
ENERGY = KE() - M1*G*DOT(P_O_P>, N1>) - M2*G*DOT(P_O_R>, N1>)
OUTPUT ENERGY
INPUT M1 = 1 KG, M2 = 1 KG, L1 = 1 M, L2 = 1 M, G = 9.81 M/S^2
INPUT Q1 = 30 DEG, Q2 = 0 DEG, U1 = 0, U2 = 0
INPUT TFINAL = 10, INTEGSTP = 0.01, ABSERR = 1E-10, RELERR = 1E-10
