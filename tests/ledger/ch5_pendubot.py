"""Chapter 5.1 pendubot: 5.1.1-5.1.40."""
from common import *

q1, q2 = symbols('q1 q2')
q1d, q2d, q1dd, q2dd = symbols('q1d q2d q1dd q2dd')
q, qd, qdd = [q1, q2], [q1d, q2d], [q1dd, q2dd]
m1, m2, L1, L2, Lc1, Lc2, I1, I2, g, u = symbols('m1 m2 L1 L2 L_c1 L_c2 I1 I2 g u', positive=True)
D = lambda e: ddt(e, q, qd, qdd)
x1c, y1c = Lc1*sin(q1), -Lc1*cos(q1)                                  # 5.1.3-4
x2c, y2c = L1*sin(q1) + Lc2*sin(q1+q2), -L1*cos(q1) - Lc2*cos(q1+q2)  # 5.1.7-8
x1cd, y1cd = Lc1*cos(q1)*q1d, Lc1*sin(q1)*q1d                          # 5.1.5-6
x2cd = L1*cos(q1)*q1d + Lc2*cos(q1+q2)*(q1d+q2d)                       # 5.1.9
y2cd = L1*sin(q1)*q1d + Lc2*sin(q1+q2)*(q1d+q2d)                       # 5.1.10
chk('5.1.5', x1cd - D(x1c)); chk('5.1.6', y1cd - D(y1c))
chk('5.1.9', x2cd - D(x2c)); chk('5.1.10', y2cd - D(y2c))
T = (Rational(1, 2)*I1*q1d**2 + Rational(1, 2)*m1*(x1cd**2 + y1cd**2) + Rational(1, 2)*m2*(x2cd**2 + y2cd**2)
     + Rational(1, 2)*I2*(q1d+q2d)**2)                                 # 5.1.1
V = m1*g*y1c + m2*g*y2c                                                # 5.1.2
E = lagrange(T, V, q, qd, qdd)
p11 = ((2*Lc2*m2*L1*cos(q2) + (L1**2 + Lc2**2)*m2 + Lc1**2*m1 + I1 + I2)*q1dd
       + (Lc2*m2*L1*cos(q2) + m2*Lc2**2 + I2)*q2dd - 2*m2*L1*Lc2*sin(q2)*q1d*q2d
       - m2*L1*Lc2*sin(q2)*q2d**2 + g*(m2*Lc2*sin(q1+q2) + (L1*m2 + Lc1*m1)*sin(q1)))    # = u
p12 = ((m2*Lc2*L1*cos(q2) + m2*Lc2**2 + I2)*q1dd + (Lc2**2*m2 + I2)*q2dd
       + m2*L1*Lc2*sin(q2)*q1d**2 + g*m2*Lc2*sin(q1+q2))                                 # = 0
chk('5.1.11', p11 - E[0])
chk('5.1.12', p12 - E[1])
M, Cq, G = split_MCG(E, qd, qdd)
M13 = Matrix([[(2*Lc2*L1*cos(q2) + L1**2 + Lc2**2)*m2 + Lc1**2*m1 + I1 + I2, (L1*cos(q2) + Lc2)*m2*Lc2 + I2],
              [(L1*cos(q2) + Lc2)*m2*Lc2 + I2, Lc2**2*m2 + I2]])
C14 = Matrix([[-m2*L1*Lc2*sin(q2)*q2d, -m2*L1*Lc2*sin(q2)*(q1d+q2d)], [m2*L1*Lc2*sin(q2)*q1d, 0]])
G15 = Matrix([g*(m2*Lc2*sin(q1+q2) + (L1*m2 + Lc1*m1)*sin(q1)), g*m2*Lc2*sin(q1+q2)])
chk('5.1.13', M13 - M)
chk('5.1.14 (C qd)', C14*Matrix(qd) - Cq)
chk('5.1.15', G15 - G)

# ---- change of coordinates: Lc2 = L2, I2 = 0, q1 = pi + dq1
dq, dqd, dqdd = symbols('dq1 dq1d dq1dd')
cc = {Lc2: L2, I2: 0}
Ef = Matrix(E) - Matrix([u, 0])
Es = Ef.subs(cc).subs({q1: pi + dq, q1d: dqd, q1dd: dqdd}).applyfunc(sp.expand)
Ms, Cs, Gs = split_MCG(Es + Matrix([u, 0]), [dqd, q2d], [dqdd, q2dd])
v17, w17 = Matrix([-L1*dqdd, q2dd]), Matrix([-L1*dqd, q2d])
M17 = Matrix([[-(2*L2*cos(q2) + L1 + L2**2/L1)*m2 - Lc1**2/L1*m1 - I1/L1, (L1*cos(q2) + L2)*m2*L2],
              [-(cos(q2) + L2/L1)*m2*L2, L2**2*m2]])
C18 = Matrix([[m2*L2*sin(q2)*q2d, -m2*L2*sin(q2)*(L1*q2d - (-L1*dqd))],
              [m2*L2/L1*sin(q2)*(-L1*dqd), 0]])
G19 = Matrix([-g*(m2*L2*sin(dq+q2) + (L1*m2 + Lc1*m1)*sin(dq)), -L2*sin(dq+q2)*g*m2])
chk('5.1.17', M17*v17 - Ms*Matrix([dqdd, q2dd]))
chk('5.1.18', C18*w17 - Cs)
chk('5.1.19', G19 - Gs)
chk('5.1.20', Matrix([u, 0]) - (Ms*Matrix([dqdd, q2dd]) + Cs + Gs - Es))
# divide first row by -L1
S2 = sp.diag(-1/L1, 1)
E2 = (S2*Es).applyfunc(sp.expand)
M21 = Matrix([[(2*L2/L1*cos(q2) + 1 + L2**2/L1**2)*m2 + Lc1**2/L1**2*m1 + I1/L1**2, -(cos(q2) + L2/L1)*m2*L2],
              [-(cos(q2) + L2/L1)*m2*L2, L2**2*m2]])
C22 = Matrix([[-m2*L2/L1*sin(q2)*q2d, m2*sin(q2)*(L2*q2d - L2/L1*(-L1*dqd))],
              [m2*L2/L1*sin(q2)*(-L1*dqd), 0]])
G23 = Matrix([g*(m2*L2/L1*sin(dq+q2) + (m2 + Lc1/L1*m1)*sin(dq)), -g*m2*L2*sin(dq+q2)])
t24 = Matrix([-u/L1, 0])
chk('5.1.21', M21*v17 - S2*Ms*Matrix([dqdd, q2dd]))
chk('5.1.22', C22*w17 - S2*Cs)
chk('5.1.23', G23 - S2*Gs)
chk('5.1.21-24 (full)', M21*v17 + C22*w17 + G23 - t24 - E2)
# divide by m2 L2 and m2 L2^2
S3 = sp.diag(1/(m2*L2), 1/(m2*L2**2))
E3 = (S3*E2).applyfunc(sp.expand)
v25, w25 = Matrix([-L1/L2*dqdd, q2dd]), Matrix([-L1/L2*dqd, q2d])
M25 = Matrix([[2*L2/L1*cos(q2) + 1 + L2**2/L1**2 + Lc1**2/L1**2*m1/m2 + I1/(m2*L1**2), -(cos(q2) + L2/L1)],
              [-(cos(q2) + L2/L1), 1]])
C26 = Matrix([[-L2/L1*sin(q2)*q2d, sin(q2)*(q2d - L2/L1*(-L1/L2*dqd))],
              [L2/L1*sin(q2)*(-L1/L2*dqd), 0]])
z = -L2/L1*(-L1/L2*dq)
G27 = Matrix([g/L2*(L2/L1*sin(z + q2) + (1 + Lc1/L1*m1/m2)*sin(z)), -g/L2*sin(z + q2)])
t28 = Matrix([-u/(m2*L1*L2), 0])
chk('5.1.25', M25*v25 - S3*S2*Ms*Matrix([dqdd, q2dd]))
chk('5.1.26', C26*w25 - S3*S2*Cs)
chk('5.1.27', G27 - S3*S2*Gs)
chk('5.1.28 / 5.1.25-28 (full)', M25*v25 + C26*w25 + G27 - t28 - E3)
# dimensionless 5.1.29-32 (Table 5.1)
k1, k2, k8, k9, gam = symbols('k1 k2 k8 k9 gamma', positive=True)
rho, rhop, rhopp, q2p, q2pp, tauN = symbols("rho rho' rho'' q2' q2'' tau_N")
sub = {dq: -k2*rho, dqd: -k2*rhop/gam, dqdd: -k2*rhopp/gam**2, q2d: q2p/gam, q2dd: q2pp/gam**2}
Ed = E3.applyfunc(lambda e: sp.expand(gam**2*e.subs(sub)))
Ed = Ed.subs(u, -tauN*m2*L2*L1/gam**2).subs(g, L2/gam**2)
Ed = Ed.subs({m1: k1*m2, I1: k8*m2*L1**2, Lc1: k9*L1}).subs(L2, k2*L1).applyfunc(sp.expand)
M29 = Matrix([[2*k2*cos(q2) + 1 + k2**2 + k9**2*k1 + k8, -(cos(q2) + k2)], [-(cos(q2) + k2), 1]])
C30 = Matrix([[-k2*sin(q2)*q2p, sin(q2)*(q2p - k2*rhop)], [k2*sin(q2)*rhop, 0]])
G31 = Matrix([k2*sin(-k2*rho + q2) + (1 + k9*k1)*sin(-k2*rho), -sin(-k2*rho + q2)])
t32 = Matrix([tauN, 0])
qpp, qp = Matrix([rhopp, q2pp]), Matrix([rhop, q2p])
Md, Cd, Gd = split_MCG(Ed + t32, qp, qpp)
chk('5.1.29', M29 - Md)
chk('5.1.30', C30*qp - Cd)
chk('5.1.31', G31 - Gd)
chk('5.1.32 (full 5.1.29-32)', M29*qpp + C30*qp + G31 - t32 - Ed)
# morphing 5.1.33-5.1.40
M33 = Matrix([[2*k2*cos(q2) + 1 + k2 + k9**2*k1 + k8, -(cos(q2) + k2)], [-(cos(q2) + k2), 1]])
chk('5.1.33 (as printed, vs 5.1.29)', M33 - M29, erratum='5.1.33')
lim = lambda e: limit(e, {k2: 0, k8: 0, k9: 1})
M34 = Matrix([[1 + k1, -cos(q2)], [-cos(q2), 1]])
chk('5.1.34', M34 - M29.applyfunc(lim))
th, thp, thpp = symbols("theta theta' theta''")
M35 = Matrix([[1 + k1, cos(th)], [-cos(th), -1]])
chk('5.1.35', M35*Matrix([rhopp, thpp]) - (M34*qpp).subs({q2: -th, q2pp: -thpp}))
chk('5.1.36 (= 5.1.31)', G31 - Gd)
Efl = (Ed).subs({q2: -th, q2p: -thp, q2pp: -thpp})
Efl = sp.diag(1, -1)*Efl
Efl = Efl.applyfunc(lambda e: sp.simplify(lim(sp.expand(e))))
Ml, Cl, Gl = split_MCG(Efl + t32, [rhop, thp], [rhopp, thpp])
M37 = Matrix([[1 + k1, cos(th)], [cos(th), 1]])
C38 = Matrix([[0, sin(th)*thp], [0, 0]])
G39 = Matrix([0, -sin(th)])
qpp2, qp2 = Matrix([rhopp, thpp]), Matrix([rhop, thp])
chk('5.1.37', M37 - Ml)
chk('5.1.38 (as printed)', C38*qp2 - Cl, erratum='5.1.38')
chk('5.1.38 with -sin(theta)theta\'', Matrix([[0, -sin(th)*thp], [0, 0]])*qp2 - Cl)
chk('5.1.39', G39 - Gl)
chk('5.1.40 / 5.1.37-40 assembled (as printed)', M37*qpp2 + C38*qp2 + G39 - t32 - Efl, erratum='5.1.38')
cart = Matrix([(k1+1)*rhopp + cos(th)*thpp - sin(th)*thp**2 - tauN, cos(th)*rhopp + thpp - sin(th)])
chk('claim: 5.1.37-40 (as printed) give 4.1.11-12', M37*qpp2 + C38*qp2 + G39 - t32 - cart, erratum='5.1.38')
chk('limit of 5.1.29-32 == 4.1.11-12', Efl - cart)
summary('5.1 pendubot')
