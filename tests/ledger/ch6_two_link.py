"""Chapter 6: two-link manipulator 6.1.1-6.1.20, dimensionless 6.3.1-6.3.16, morphing 6.4.1-6.4.6."""
from common import *

q1, q2 = symbols('q1 q2')
q1d, q2d, q1dd, q2dd = symbols('q1d q2d q1dd q2dd')
q, qd, qdd = [q1, q2], [q1d, q2d], [q1dd, q2dd]
m1, m2, L1, L2, Lc1, Lc2, I1, I2, g, u1, u2 = symbols('m1 m2 L1 L2 L_c1 L_c2 I1 I2 g u1 u2', positive=True)
D = lambda e: ddt(e, q, qd, qdd)
x1c, y1c = Lc1*cos(q1), Lc1*sin(q1)                                   # 6.1.3-4
x1cd, y1cd = -Lc1*sin(q1)*q1d, Lc1*cos(q1)*q1d                        # 6.1.5-6
x2c, y2c = L1*cos(q1) + Lc2*cos(q1+q2), L1*sin(q1) + Lc2*sin(q1+q2)   # 6.1.7-8
x2cd = -L1*sin(q1)*q1d - Lc2*sin(q1+q2)*(q1d+q2d)                     # 6.1.9
y2cd = L1*cos(q1)*q1d + Lc2*cos(q1+q2)*(q1d+q2d)                      # 6.1.10
chk('6.1.5', x1cd - D(x1c)); chk('6.1.6', y1cd - D(y1c))
chk('6.1.9', x2cd - D(x2c)); chk('6.1.10', y2cd - D(y2c))
T = (Rational(1, 2)*I1*q1d**2 + Rational(1, 2)*m1*(x1cd**2 + y1cd**2) + Rational(1, 2)*m2*(x2cd**2 + y2cd**2)
     + Rational(1, 2)*I2*(q1d+q2d)**2)                                # 6.1.1
V = m1*g*y1c + m2*g*y2c                                               # 6.1.2
E = lagrange(T, V, q, qd, qdd)
p11 = ((2*Lc2*m2*L1*cos(q2) + (L1**2 + Lc2**2)*m2 + Lc1**2*m1 + I1 + I2)*q1dd
       + (Lc2*m2*L1*cos(q2) + m2*Lc2**2 + I2)*q2dd - 2*m2*L1*Lc2*sin(q2)*q1d*q2d
       - m2*L1*Lc2*sin(q2)*q2d**2 + g*(m2*Lc2*cos(q1+q2) + (L1*m2 + Lc1*m1)*cos(q1)))   # = u1
p12 = ((m2*Lc2*L1*cos(q2) + m2*Lc2**2 + I2)*q1dd + (Lc2**2*m2 + I2)*q2dd
       + m2*L1*Lc2*sin(q2)*q1d**2 + g*m2*Lc2*cos(q1+q2))                                # = u2
chk('6.1.11', p11 - E[0])
chk('6.1.12', p12 - E[1])
M, Cq, G = split_MCG(E, qd, qdd)
M13 = Matrix([[(2*Lc2*L1*cos(q2) + L1**2 + Lc2**2)*m2 + Lc1**2*m1 + I1 + I2, (L1*cos(q2) + Lc2)*m2*Lc2 + I2],
              [(L1*cos(q2) + Lc2)*m2*Lc2 + I2, Lc2**2*m2 + I2]])
C14 = Matrix([[-m2*L1*Lc2*sin(q2)*q2d, -m2*L1*Lc2*sin(q2)*(q1d+q2d)], [m2*L1*Lc2*sin(q2)*q1d, 0]])
G15 = Matrix([g*(m2*Lc2*cos(q1+q2) + (L1*m2 + Lc1*m1)*cos(q1)), g*m2*Lc2*cos(q1+q2)])
chk('6.1.13', M13 - M); chk('6.1.14 (C qd)', C14*Matrix(qd) - Cq); chk('6.1.15', G15 - G)
cc = {Lc2: L2, I2: 0}
M17 = Matrix([[(2*L2*L1*cos(q2) + L1**2 + L2**2)*m2 + Lc1**2*m1 + I1, (L1*cos(q2) + L2)*m2*L2],
              [(L1*cos(q2) + L2)*m2*L2, L2**2*m2]])
C18 = Matrix([[-m2*L1*L2*sin(q2)*q2d, -m2*L1*L2*sin(q2)*(q1d+q2d)], [m2*L1*L2*sin(q2)*q1d, 0]])
G19 = Matrix([g*(m2*L2*cos(q1+q2) + (L1*m2 + Lc1*m1)*cos(q1)), g*m2*L2*cos(q1+q2)])
chk('6.1.17', M17 - M.subs(cc)); chk('6.1.18 (C qd)', C18*Matrix(qd) - Cq.subs(cc)); chk('6.1.19', G19 - G.subs(cc))

# ---- 6.3.1: q1 = pi/2 + dq1
dq, dqd, dqdd = symbols('dq1 dq1d dq1dd')
tau = Matrix([u1, u2])
Es = (Matrix(E) - tau).subs(cc).subs({q1: pi/2 + dq, q1d: dqd, q1dd: dqdd}).applyfunc(sp.expand)
Ms, Cs, Gs = split_MCG(Es + tau, [dqd, q2d], [dqdd, q2dd])
v1, w1 = Matrix([dqdd*L1, q2dd]), Matrix([dqd*L1, q2d])
M631 = Matrix([[(2*L2*cos(q2) + L1 + L2**2/L1)*m2 + (Lc1**2*m1 + I1)/L1, (L1*cos(q2) + L2)*m2*L2],
               [(cos(q2) + L2/L1)*m2*L2, L2**2*m2]])
C632 = Matrix([[-m2*L2*sin(q2)*q2d, -m2*L2*sin(q2)*((dqd*L1) + L1*q2d)], [m2*L2/L1*sin(q2)*(dqd*L1), 0]])
G633 = Matrix([g*(m2*L2*cos(pi/2 + dq + q2) + (L1*m2 + Lc1*m1)*cos(pi/2 + dq)), g*m2*L2*cos(pi/2 + dq + q2)])
chk('6.3.1', M631*v1 - Ms*Matrix([dqdd, q2dd]))
chk('6.3.2', C632*w1 - Cs)
chk('6.3.3', G633 - Gs)
chk('6.3.4', tau - (Ms*Matrix([dqdd, q2dd]) + Cs + Gs - Es))
S2 = sp.diag(1/L1, 1)
E2 = (S2*Es).applyfunc(sp.expand)
M635 = Matrix([[(2*L2/L1*cos(q2) + 1 + L2**2/L1**2)*m2 + (Lc1**2*m1 + I1)/L1**2, (cos(q2) + L2/L1)*m2*L2],
               [(cos(q2) + L2/L1)*m2*L2, L2**2*m2]])
C636 = Matrix([[-m2*L2/L1*sin(q2)*q2d, -m2*L2/L1*sin(q2)*((dqd*L1) + L1*q2d)], [m2*L2/L1*sin(q2)*(dqd*L1), 0]])
G637 = Matrix([-g*(m2*L2/L1*sin(dq + q2) + (m2 + Lc1/L1*m1)*sin(dq)), -g*m2*L2*sin(dq + q2)])
t638 = Matrix([u1/L1, u2])
chk('6.3.5', M635*v1 - S2*Ms*Matrix([dqdd, q2dd]))
chk('6.3.6', C636*w1 - S2*Cs)
chk('6.3.7', G637 - S2*Gs)
chk('6.3.8 / 6.3.5-8 full', M635*v1 + C636*w1 + G637 - t638 - E2)
S3 = sp.diag(1/(m2*L2), 1/(m2*L2**2))
E3 = (S3*E2).applyfunc(sp.expand)
v9, w9 = Matrix([dqdd*L1/L2, q2dd]), Matrix([dqd*L1/L2, q2d])
M639 = Matrix([[(2*L2/L1*cos(q2) + 1 + L2**2/L1**2) + (Lc1**2*m1 + I1)/(m2*L1**2), cos(q2) + L2/L1],
               [cos(q2) + L2/L1, 1]])
C6310 = Matrix([[-L2/L1*sin(q2)*q2d, -sin(q2)*(L2/L1*(dqd*L1/L2) + q2d)], [L2/L1*sin(q2)*(dqd*L1/L2), 0]])
z = L2/L1*(dq*L1/L2)
G6311_row1 = -g/L2*(L2/L1*sin(z + q2) + (1 + Lc1/L1*m1/m2)*sin(z))
t6312 = Matrix([u1/(m2*L1*L2), u2/(m2*L2**2)])
chk('6.3.9', M639*v9 - S3*S2*Ms*Matrix([dqdd, q2dd]))
chk('6.3.10', C6310*w9 - S3*S2*Cs)
chk('6.3.11 row 1 (row 2 missing in OCR)', G6311_row1 - (S3*S2*Gs)[0])
print('      derived 6.3.11 row 2 =', sp.simplify((S3*S2*Gs)[1]))
chk('6.3.12', t6312 - S3*S2*tau)
# 6.3.13-16 (Table 6.1)
k1, k2, k8, k9, gam = symbols('k1 k2 k8 k9 gamma', positive=True)
rho, rhop, rhopp, q2p, q2pp, tN, tN2 = symbols("rho rho' rho'' q2' q2'' tau_N tau_N2")
sub = {dq: k2*rho, dqd: k2*rhop/gam, dqdd: k2*rhopp/gam**2, q2d: q2p/gam, q2dd: q2pp/gam**2}
Ed = E3.applyfunc(lambda e: sp.expand(gam**2*e.subs(sub)))
Ed = Ed.subs({u1: tN*m2*L2*L1/gam**2, u2: tN2*m2*L2**2/gam**2}).subs(g, L2/gam**2)
Ed = Ed.subs({m1: k1*m2, I1: k8*m2*L1**2, Lc1: k9*L1}).subs(L2, k2*L1).applyfunc(sp.expand)
M6313 = Matrix([[2*k2*cos(q2) + 1 + k2**2 + k9**2*k1 + k8, cos(q2) + k2], [cos(q2) + k2, 1]])
C6314 = Matrix([[-k2*sin(q2)*q2p, -sin(q2)*(k2*rhop + q2p)], [k2*sin(q2)*rhop, 0]])
G6315 = Matrix([-k2*sin(k2*rho + q2) - (1 + k9*k1)*sin(k2*rho), -sin(k2*rho + q2)])
t6316 = Matrix([tN, tN2])
qpp, qp = Matrix([rhopp, q2pp]), Matrix([rhop, q2p])
Md, Cd, Gd = split_MCG(Ed + t6316, qp, qpp)
chk('6.3.13', M6313 - Md); chk('6.3.14', C6314*qp - Cd); chk('6.3.15', G6315 - Gd)
chk('6.3.16 / 6.3.13-16 full', M6313*qpp + C6314*qp + G6315 - t6316 - Ed)
# 6.4 morphing: k2 -> 0, k8 -> 0, k9 -> 1, rho fixed
lim = lambda e: limit(sp.expand(e), {k2: 0, k8: 0, k9: 1})
chk('6.4.1 (= 6.3.13)', M6313 - Md)
chk('6.4.2', Matrix([0, -sin(q2)]) - G6315.applyfunc(lambda e: limit(e, {k2: 0})))
El = Ed.applyfunc(lim)
Ml, Cl, Gl = split_MCG(El + t6316, qp, qpp)
chk('6.4.3', Matrix([[1 + k1, cos(q2)], [cos(q2), 1]]) - Ml)
chk('6.4.4 (C q\')', Matrix([[0, -sin(q2)*q2p], [0, 0]])*qp - Cl)
chk('6.4.5', Matrix([0, -sin(q2)]) - Gl)
cart = Matrix([(k1+1)*rhopp + cos(q2)*q2pp - sin(q2)*q2p**2 - tN, cos(q2)*rhopp + q2pp - sin(q2) - tN2])
chk('6.4.6 / claim 6.4.3-6 == fully actuated 4.1.11-12', El - cart)
summary('chapter 6')
