"""Chapter 4: inverted pendulum cart 4.1.1-4.1.13, rotary pendulum 4.2.1-4.2.12, morphing 4.3.1-4.3.4."""
from common import *

# ---------------- 4.1 cart-pole
x, th = symbols('x theta')
xd, thd, xdd, thdd = symbols('xd thetad xdd thetadd')
q, qd, qdd = [x, th], [xd, thd], [xdd, thdd]
mc, mp, l, g, tau = symbols('m_c m_p l g tau_IPC', positive=True)
T = Rational(1, 2)*mp*l**2*thd**2 + Rational(1, 2)*(mc+mp)*xd**2 + mp*l*cos(th)*thd*xd   # 4.1.1
V = mp*g*l*cos(th)                                                                      # 4.1.2
pgeo = Matrix([x + l*sin(th), l*cos(th)])
vg = Matrix([ddt(c, q, qd, qdd) for c in pgeo])
chk('4.1.1 (vs cart + point-mass pendulum geometry)', T - (Rational(1, 2)*mc*xd**2 + Rational(1, 2)*mp*vg.dot(vg)))
chk('4.1.2 (V = m_p g y_p)', V - mp*g*pgeo[1])
E = lagrange(T, V, q, qd, qdd)
p3 = (mc+mp)*xdd + mp*l*cos(th)*thdd - mp*l*sin(th)*thd**2          # = tau
p4 = mp*l*cos(th)*xdd + mp*l**2*thdd - mp*l*g*sin(th)               # = 0
chk('4.1.3', p3 - E[0])
chk('4.1.4', p4 - E[1])
M, Cq, G = split_MCG(E, qd, qdd)
chk('4.1.5', Matrix([[mc+mp, mp*l*cos(th)], [mp*l*cos(th), mp*l**2]]) - M)
chk('4.1.6 (C qd)', Matrix([[0, -mp*l*sin(th)*thd], [0, 0]])*Matrix(qd) - Cq)
chk('4.1.7', Matrix([0, -mp*l*g*sin(th)]) - G)
p9 = (mc+mp)/mp*xdd/l + cos(th)*thdd - sin(th)*thd**2 - tau/(mp*l)
p10 = cos(th)*xdd/l + thdd - g/l*sin(th)
chk('4.1.9 (= (4.1.3 - tau)/(m_p l))', p9 - (E[0] - tau)/(mp*l))
chk('4.1.10 (= 4.1.4/(m_p l^2))', p10 - E[1]/(mp*l**2))
k1, k2, gam = symbols('k1 k2 gamma', positive=True)
rho, rhop, rhopp, thp, thpp, tauN = symbols("rho rho' rho'' theta' theta'' tau_N")
sub = {mc: k1*mp, x: l*rho, xd: l*rhop/gam, xdd: l*rhopp/gam**2, thd: thp/gam, thdd: thpp/gam**2}
e9 = sp.expand((gam**2*p9).subs(sub).subs({g: l/gam**2, tau: tauN*mp*l/gam**2}))
e10 = sp.expand((gam**2*p10).subs(sub).subs({g: l/gam**2}))
p11 = (k1+1)*rhopp + cos(th)*thpp - sin(th)*thp**2 - tauN
p12 = cos(th)*rhopp + thpp - sin(th)
chk('4.1.11', p11 - e9)
chk('4.1.12', p12 - e10)
chk('4.1.13', Matrix([[k1+1, cos(th)], [cos(th), 1]]) - Matrix([e9, e10]).jacobian(Matrix([rhopp, thpp])))
cart_dimless = Matrix([p11, p12])

# ---------------- 4.2 rotary pendulum
ph = symbols('phi')
phd, phdd = symbols('phid phidd')
q, qd, qdd = [ph, th], [phd, thd], [phdd, thdd]
ma, R, tauRP = symbols('m_a R tau_RP', positive=True)
T = (Rational(1, 2)*mp*l**2*thd**2 + Rational(1, 2)*(mp+ma)*R**2*phd**2 + mp*l*R*cos(th)*phd*thd
     + Rational(1, 2)*mp*l**2*sin(th)**2*phd**2)                                      # 4.2.1
V = mp*g*l*cos(th)                                                                    # 4.2.2
# independent check of 4.2.1 from a Furuta-pendulum geometry (arm tip at R, pendulum mass tilts tangentially)
tip = Matrix([R*cos(ph), R*sin(ph), 0])
et = Matrix([-sin(ph), cos(ph), 0])
pm = tip + l*sin(th)*et + Matrix([0, 0, l*cos(th)])
vpm = Matrix([ddt(c, q, qd, qdd) for c in pm])
Tgeo = Rational(1, 2)*mp*vpm.dot(vpm) + Rational(1, 2)*ma*R**2*phd**2
chk('4.2.1 (vs point-mass Furuta geometry)', T - Tgeo)
E = lagrange(T, V, q, qd, qdd)
p3 = (((mp+ma)*R**2 + mp*l**2*sin(th)**2)*phdd + mp*l*R*cos(th)*thdd
      + 2*mp*l**2*sin(th)*cos(th)*phd*thd - mp*l*R*sin(th)*thd**2)                     # = tau_RP
p4 = mp*l**2*thdd + mp*l*R*cos(th)*phdd - mp*l**2*sin(th)*cos(th)*phd**2 - mp*g*l*sin(th)
chk('4.2.3', p3 - E[0])
chk('4.2.4', p4 - E[1])
M, Cq, G = split_MCG(E, qd, qdd)
chk('4.2.5', Matrix([[(mp+ma)*R**2 + mp*l**2*sin(th)**2, mp*l*R*cos(th)], [mp*l*R*cos(th), mp*l**2]]) - M)
C6 = Matrix([[mp*l**2*sin(th)*cos(th)*thd, -mp*l*R*sin(th)*thd + mp*l**2*sin(th)*cos(th)*phd],
             [-mp*l**2*sin(th)*cos(th)*phd, 0]])
chk('4.2.6 (C qd)', C6*Matrix(qd) - Cq)
chk('4.2.7', Matrix([0, -mp*l*g*sin(th)]) - G)
p9 = ((mp+ma)/mp*(R/l*phdd) + (l/R)**2*sin(th)**2*(R/l*phdd) + cos(th)*thdd
      + 2*(l/R)**2*sin(th)*cos(th)*(R/l*phd)*thd - sin(th)*thd**2 - tauRP/(mp*l*R))
p10 = thdd + cos(th)*(R/l*phdd) - (l/R)**2*sin(th)*cos(th)*(R/l*phd)**2 - g/l*sin(th)
chk('4.2.9 (=(4.2.3 - tau)/(m_p l R))', p9 - (E[0] - tauRP)/(mp*l*R))
chk('4.2.10 (=4.2.4/(m_p l^2))', p10 - E[1]/(mp*l**2))
sub = {ma: k1*mp, phd: l*rhop/(R*gam), phdd: l*rhopp/(R*gam**2), thd: thp/gam, thdd: thpp/gam**2}
e9 = sp.expand((gam**2*p9).subs(sub).subs({g: l/gam**2, tauRP: tauN*mp*l*R/gam**2}).subs(l, k2*R))
e10 = sp.expand((gam**2*p10).subs(sub).subs({g: l/gam**2}).subs(l, k2*R))
p11 = (1 + k1 + k2**2*sin(th)**2)*rhopp + cos(th)*thpp + 2*k2**2*sin(th)*cos(th)*rhop*thp - sin(th)*thp**2 - tauN
p12 = thpp + cos(th)*rhopp - k2**2*sin(th)*cos(th)*rhop**2 - sin(th)
chk('4.2.11', p11 - e9)
chk('4.2.12', p12 - e10)

# ---------------- 4.3 morphing
chk('4.3.1', Matrix([[1 + k1 + k2**2*sin(th)**2, cos(th)], [cos(th), 1]]) - Matrix([e9, e10]).jacobian(Matrix([rhopp, thpp])))
Vn = cos(th)
Gn = Matrix([e9, e10]).subs({rhopp: 0, thpp: 0, rhop: 0, thp: 0, tauN: 0})
chk('4.3.2 (grad of V=cos(theta) == G of 4.2.11-12)', Matrix([sp.diff(Vn, rho), sp.diff(Vn, th)]) - Gn)
p43 = (1 + k1)*rhopp + cos(th)*thpp - sin(th)*thp**2 - tauN
p44 = thpp + cos(th)*rhopp - sin(th)
chk('4.3.3', p43 - limit(p11, {k2: 0}))
chk('4.3.4', p44 - limit(p12, {k2: 0}))
chk('claim 4.3.3-4 == 4.1.11-12', Matrix([p43, p44]) - cart_dimless)
summary('chapter 4')
