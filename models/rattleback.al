% Kane and Levinson's rattleback ("Realistic mathematical modeling of the
% rattleback", 1982): the ellipsoid X^2/A^2 + Y^2/B^2 + Z^2/C^2 = 1 on the
% body axes R1, R2, R3 rolls without slip on a horizontal plane. N3 points
% down (gravity G*N3>); R3 points down at rest (E0 = 1). The mass centre RO
% is H*R3> from the ellipsoid's centre, towards the lowest point. The
% central inertia has the product I12 in the R1-R2 plane (their D): the
% twist of the principal axes that makes it reverse its spin.
% Orientation by Euler parameters E0..E3 (no singular attitude), the
% speeds W1..W3 (angular velocity on R's basis), RO's horizontal position
% X, Y. The same model as `kanegen simulate --system rattleback`.
NEWTONIAN N
BODIES R
POINTS P
MOTIONVARIABLES' E{0:3}', W{3}', X', Y'
CONSTANTS A+, B+, C+, H, M+, I1+, I2+, I3+, I12, G
EULERPARAMETERS(N, R, E0, E1, E2, E3, W1, W2, W3)
% the downward vertical on R's basis; the contact point P is the lowest
% point of the ellipsoid, the one whose outward normal is the vertical
MU1 = DOT(N3>, R1>)
MU2 = DOT(N3>, R2>)
MU3 = DOT(N3>, R3>)
S = SQRT(A^2*MU1^2 + B^2*MU2^2 + C^2*MU3^2)
CONTACT1 = A^2*MU1/S
CONTACT2 = B^2*MU2/S
CONTACT3 = C^2*MU3/S
P_RO_P> = CONTACT1*R1> + CONTACT2*R2> + (CONTACT3 - H)*R3>
% rolling without slip: R's point at P is still
V_RO_N> = CROSS(W_R_N>, -P_RO_P>)
X' = DOT(V_RO_N>, N1>)
Y' = DOT(V_RO_N>, N2>)
MASS R = M
INERTIA R, I1, I2, I3, I12, 0, 0
GRAVITY(G*N3>)
ZERO = FR() + FRSTAR()
KANE()
% kinetic plus gravitational energy (datum: the plane; RO's height above
% it is P_RO_P> . N3>), and the spin: the upward component of the angular
% velocity, positive anticlockwise seen from above
ENERGY = KE() + M*G*DOT(P_RO_P>, N3>)
SPIN = -DOT(W_R_N>, N3>)
OUTPUT ENERGY, SPIN, CONTACT1, CONTACT2, CONTACT3
% Kane and Levinson's parameters (SI units) and their initial state: tilts
% of 0.5 deg about N1 then about the new 2-axis, W3 = -5 rad/s (R3 points
% down: anticlockwise seen from above)
INPUT A = 0.2, B = 0.03, C = 0.02, H = 0.01, M = 1
INPUT I1 = 2E-4, I2 = 1.6E-3, I3 = 1.7E-3, I12 = -2E-5, G = 9.81
INPUT E0 = 0.9999809615320856, E1 = 0.004363267749186967
INPUT E2 = 0.004363267749186967, E3 = 1.9038467914355635E-5
INPUT W1 = 0, W2 = 0, W3 = -5, X = 0, Y = 0
