"""Section 3.2 ball and arc (3.2.1-3.2.49) and section 3.3 morphing (3.3.1-3.3.9)."""
from common import *

th, ph = symbols('theta phi')
thd, phd, thdd, phdd = symbols('thetad phid thetadd phidd')
q, qd, qdd = [th, ph], [thd, phd], [thdd, phdd]
m, g, R0, R, JB, Ja, ma, la, tau = symbols('m g R_o R J_B J_arc m_a l_arc tau_BA', positive=True)
H = symbols('H', real=True)
D = lambda e: ddt(e, q, qd, qdd)
Ff_, N_ = symbols('F_f N')

# ---- kinematics 3.2.1-3.2.6
xc = (R+R0)*sin(ph-th) + (R-H)*sin(th)     # 3.2.1
yc = (R+R0)*cos(ph-th) - (R-H)*cos(th)     # 3.2.2
xcd_p = (R+R0)*cos(ph-th)*(phd-thd) + (R-H)*cos(th)*thd       # 3.2.3
ycd_p = -(R+R0)*sin(ph-th)*(phd-thd) + (R-H)*sin(th)*thd      # 3.2.4
chk('3.2.3', xcd_p - D(xc))
chk('3.2.4', ycd_p - D(yc))
xcdd_p = (R+R0)*(cos(ph-th)*(phdd-thdd) - sin(ph-th)*(phd-thd)**2) + (R-H)*(cos(th)*thdd - sin(th)*thd**2)
ycdd_p = -(R+R0)*(cos(ph-th)*(phd-thd)**2 + sin(ph-th)*(phdd-thdd)) + (R-H)*(sin(th)*thdd + cos(th)*thd**2)
chk('3.2.5', xcdd_p - D(xcd_p))
chk('3.2.6', ycdd_p - D(ycd_p))

# ---- ball angular velocity 3.2.10-3.2.16
k = Matrix([0, 0, 1])
r_so = (R-H)*Matrix([sin(th), -cos(th), 0])        # 3.2.11
r_ds = Matrix([R*sin(ph-th), R*cos(ph-th), 0])     # 3.2.12
r_do = r_so + r_ds                                 # 3.2.10
e_r = r_ds/R
e_t = -k.cross(e_r)
v_d = (thd*k).cross(r_do)
v_c = Matrix([xcd_p, ycd_p, 0])
thBAd_der = -((v_c - v_d).dot(e_t))/R0      # 3.2.13
thBAd = -phd*(R+R0)/R0 + thd                        # 3.2.14
thBAdd = -phdd*(R+R0)/R0 + thdd                     # 3.2.15
thBA = -ph*(R+R0)/R0 + th                           # 3.2.16
chk('3.2.14 (from 3.2.13)', thBAd - thBAd_der)
chk('3.2.15', thBAdd - D(thBAd))
chk('3.2.16', D(thBA) - thBAd)
# rolling-without-slip sanity: contact-point velocity of the ball equals that of the arc
v_ball_contact = v_c + (thBAd*k).cross(-R0*e_r)
chk('rolling check: 3.2.14 gives zero slip', v_ball_contact - v_d)

chk('3.2.1/3.2.2 (ball centre = r_s/o + (R+R_o) e_r)', Matrix([xc, yc, 0]) - (r_so + (R+R0)*e_r))
Fv = Ff_*e_t + N_*e_r + Matrix([0, -m*g, 0]) - m*Matrix([xcdd_p, ycdd_p, 0])
chk('3.2.7 (Newton X with F_f along e_t, N along e_r)', (Ff_*cos(ph-th) + N_*sin(ph-th) - m*xcdd_p) - Fv[0])
chk('3.2.8 (Newton Y)', (-m*g - Ff_*sin(ph-th) + N_*cos(ph-th) - m*ycdd_p) - Fv[1])
# ---- Newton-Euler 3.2.7-3.2.9, 3.2.17-3.2.20
A, b = sp.linear_eq_to_matrix([Ff_*cos(ph-th) + N_*sin(ph-th) - m*xcdd_p,             # 3.2.7
                               -m*g - Ff_*sin(ph-th) + N_*cos(ph-th) - m*ycdd_p], [Ff_, N_])  # 3.2.8
sol = A.adjugate()*b/A.det()   # Cramer's rule: [F_f, N]
psi = symbols('psi')   # e_r's angle phi - theta
def in_contact_angle(e):
    """e rewritten exactly through the contact angle psi: sin(psi)**2 + cos(psi)**2 = 1 (the
    determinant of 3.2.7-3.2.8), theta = phi - psi, the sines and cosines expanded, cos(psi)**2
    = 1 - sin(psi)**2, psi = phi - theta. It gives the contact forces' short form (sympy's
    simplify's, in a fortieth of its time) and Lagrange's M's (the terms 3.2.41 prints)."""
    e = e.xreplace({sin(ph-th)**2 + cos(ph-th)**2: 1}).subs(th, ph - psi)
    e = sp.expand(sp.expand(sp.expand_trig(e)).subs(cos(psi)**2, 1 - sin(psi)**2))
    return sp.factor_terms(e.subs(psi, ph - th))
Ff, N = sol.applyfunc(in_contact_angle)
ball_printed = -R0*Ff - JB*thBAdd            # 3.2.9 as printed:  -R_o F_f = J_B thBAdd
ball_fixed = R0*Ff - JB*thBAdd               # with   +R_o F_f = J_B thBAdd  (moment of F_f e_t applied at -R_o e_r)
# direct moment of the friction force about the ball centre (z-component)
Fvec = Ff_*Matrix([cos(ph-th), -sin(ph-th), 0])   # direction used in 3.2.7-3.2.8
Nvec = N_*Matrix([sin(ph-th), cos(ph-th), 0])
mom = ((-R0*e_r).cross(Fvec + Nvec))[2]
chk('3.2.9 (moment of contact forces about ball centre = -R_o F_f ?)', mom - (-R0*Ff_),
    note='moment actually = +R_o F_f', erratum='3.2.9')
p17 = ((-m*R0**2 - R*R0*m - JB + (R-H)*R0*m*cos(ph))*thdd + (R*R0*m + R0**2*m + JB*(R/R0 + 1))*phdd
       - (R0*m*(R-H)*sin(ph))*thd**2 - g*sin(ph-th)*R0*m)
chk('3.2.17 from 3.2.7-3.2.9 AS PRINTED (p17 - ball eq)', p17 - ball_printed, erratum='3.2.9')
chk('3.2.17 from 3.2.7-3.2.9 AS PRINTED (p17 + ball eq)', p17 + ball_printed, erratum='3.2.9')
chk('3.2.17 from 3.2.7,3.2.8 and R_oF_f=J_B thBAdd', p17 - ball_fixed)
p18 = ((R+R0)*(-m*R0 - R*m - JB/R0 + (R-H)*m*cos(ph))*thdd + (R+R0)**2*(m + JB/R0**2)*phdd
       - ((R+R0)*m*(R-H)*sin(ph))*thd**2 - (R+R0)*g*sin(ph-th)*m)
chk('3.2.18 (= 3.2.17*(R+R_o)/R_o)', p18 - p17*(R+R0)/R0)
lhs19 = -(R-H)*N_*sin(ph) + Ff_*(R - (R-H)*cos(ph)) + g*ma*la*sin(th) + tau    # = Jarc thdd  (3.2.19)
# check the moment of the ball's contact forces on the arc about o
mom_arc = (r_do.cross(-(Fvec + Nvec)))[2]
chk('3.2.19 (moment of -N e_r - F_f e_t at contact about o)', mom_arc - (lhs19 - g*ma*la*sin(th) - tau))
p20 = ((-2*(R+R0)*(R-H)*m*cos(ph) + Ja + (2*R**2 - 2*H*R + 2*R*R0 + R0**2 + H**2)*m + JB)*thdd
       - (R+R0)*(m*R0 + R*m + JB/R0 - (R-H)*m*cos(ph))*phdd
       + (2*(R+R0)*m*(R-H)*sin(ph))*phd*thd - (R+R0)*m*(R-H)*sin(ph)*phd**2
       + g*(R+R0)*m*sin(ph-th) + g*((R-H)*m - la*ma)*sin(th))    # = tau
# "adding (3.2.9) to (3.2.19)":  lhs19 + lhs9 = Jarc thdd + J_B thBAdd
fs = {Ff_: Ff, N_: N}
add_printed = (Ja*thdd + JB*thBAdd) - (lhs19 + (-R0*Ff_))      # using printed 3.2.9 (lhs -R_oF_f)
add_fixed = (Ja*thdd + JB*thBAdd) - (lhs19 + (R0*Ff_))         # using R_oF_f = J_B thBAdd
chk('3.2.20 from 3.2.19 + 3.2.9 AS PRINTED', (p20 - tau) - add_printed.subs(fs), erratum='3.2.9')
chk('3.2.20 from 3.2.19 + (R_oF_f = J_B thBAdd)', (p20 - tau) - add_fixed.subs(fs))

# ---- Lagrange 3.2.26-3.2.30
T = Rational(1, 2)*Ja*thd**2 + Rational(1, 2)*JB*thBAd**2 + Rational(1, 2)*m*(xcd_p**2 + ycd_p**2)   # 3.2.26
V = m*g*((R+R0)*cos(ph-th) - (R-H)*cos(th)) + ma*g*la*cos(th)                                      # 3.2.28
chk('3.2.28 (V = m g y_c + m_a g l_arc cos)', V - (m*g*yc + ma*g*la*cos(th)))
p27 = 1/(2*R0**2)*(2*m*thd*R0**2*(phd-thd)*(R+R0)*(R-H)*cos(ph) + Ja*R0**2*thd**2 + JB*thd**2*R0**2
                   + m*R0**4*(phd-thd)**2 + 2*m*R*R0**3*(phd-thd)**2 + phd**2*(JB + m*R**2)*R0**2 + JB*R**2*phd**2
                   + (-2*R*H + 2*R**2 + H**2)*m*thd**2*R0**2 - 2*phd*(JB + m*R**2)*thd*R0**2
                   + 2*R*phd*JB*(phd-thd)*R0)
chk('3.2.27', p27 - T)
E = lagrange(T, V, q, qd, qdd, tidy=in_contact_angle)   # E[0] = tau_BA, E[1] = 0 (3.2.41 prints M)
p29 = (-(R+R0)*(m*R0 + R*m + JB/R0 - (R-H)*m*cos(ph))*thdd + (R+R0)**2*(m + JB/R0**2)*phdd
       - (R+R0)*m*(R-H)*sin(ph)*thd**2 - (R+R0)*g*sin(ph-th)*m)
p30 = p20   # printed 3.2.30 is character-for-character the same expression as 3.2.20
p30 = ((-2*(R+R0)*(R-H)*m*cos(ph) + Ja + (2*R**2 - 2*H*R + 2*R*R0 + R0**2 + H**2)*m + JB)*thdd
       - (R+R0)*(m*R0 + R*m + JB/R0 - (R-H)*m*cos(ph))*phdd
       + (2*(R+R0)*m*(R-H)*sin(ph))*phd*thd - (R+R0)*m*(R-H)*sin(ph)*phd**2
       + g*(R+R0)*m*sin(ph-th) + g*((R-H)*m - la*ma)*sin(th))
chk('3.2.29', p29 - E[1])
chk('3.2.30', p30 - E[0])
chk('3.2.18 (vs Lagrange)', p18 - E[1])
chk('3.2.20 (vs Lagrange)', p20 - E[0])
chk('claim 3.2.29 == 3.2.18', p29 - p18)
chk('claim 3.2.30 == 3.2.20', p30 - p20)

M, Cq, G = split_MCG(E, qd, qdd)
M1p = -2*m*(R+R0)*(R-H)*cos(ph) + Ja + (2*R**2 - 2*H*R + 2*R*R0 + R0**2 + H**2)*m + JB
M2p = -(R+R0)*(-m*(R-H)*cos(ph) + m*R + m*R0 + JB/R0)
Mp = Matrix([[M1p, M2p], [M2p, (R+R0)**2*(m + JB/R0**2)]])
Cp = Matrix([[phd*(R-H)*sin(ph)*m*(R+R0), -(R-H)*sin(ph)*m*(phd-thd)*(R+R0)],
             [-thd*(R-H)*sin(ph)*m*(R+R0), 0]])
Gp = Matrix([g*(R0+R)*m*sin(ph-th) + g*((R-H)*m - ma*la)*sin(th), -m*g*(R0+R)*sin(ph-th)])
chk('3.2.21/3.2.22', Mp - M)
chk('3.2.23 (C*qd)', Cp*Matrix(qd) - Cq)
chk('3.2.24', Gp - G)

# ---- literature 3.2.31-3.2.39
red = lambda e: sp.expand(e).subs(JB, 0).subs({R0: 0, la: 0})
xcd32 = R*cos(ph-th)*(phd-thd) + (R-H)*cos(th)*thd
ycd32 = -R*sin(ph-th)*(phd-thd) + (R-H)*sin(th)*thd
chk('3.2.32', xcd32 - xcd_p.subs(R0, 0))
chk('3.2.33', ycd32 - ycd_p.subs(R0, 0))
T31 = Rational(1, 2)*Ja*thd**2 + Rational(1, 2)*m*(xcd32**2 + ycd32**2)
chk('3.2.31', T31 - red(T))
y34 = R*cos(ph-th) - (R-H)*cos(th)
V34 = m*g*y34
chk('3.2.34', V34 - red(V))
E31 = lagrange(T31, V34, q, qd, qdd)
M31, C31, G31 = split_MCG(E31, qd, qdd)
M1_36 = -2*R*m*(R-H)*cos(ph) + Ja + (R**2 + (R-H)**2)*m
M35 = Matrix([[M1_36, -R*m*(R - (R-H)*cos(ph))], [-R*m*(R - (R-H)*cos(ph)), R**2*m]])
C37 = Matrix([[R*m*(R-H)*sin(ph)*phd, -R*m*(R-H)*sin(ph)*(phd-thd)], [-R*m*(R-H)*sin(ph)*thd, 0]])
G38 = Matrix([g*R*m*sin(ph-th) + g*(R-H)*m*sin(th), -R*g*sin(ph-th)*m])
chk('3.2.35/3.2.36', M35 - M31)
chk('3.2.37 (C*qd)', C37*Matrix(qd) - C31)
chk('3.2.38', G38 - G31)
chk('3.2.35-38 == reduced 3.2.21-24', (M35 - M.applyfunc(red)).applyfunc(sp.expand))

# ---- dimensionless 3.2.40-3.2.44
S = sp.diag(1/(m*R0**2), 1/(m*R0*(R+R0)))
Vv = sp.diag(1, R0/(R+R0))               # qdd = Vv*[thdd, (R+R0)/R0 phdd]
Md = (S*M*Vv).applyfunc(sp.expand)
Cqd = (S*Cq).applyfunc(sp.expand)
Gd = (S*G).applyfunc(sp.expand)
M1_41 = (-2*(R+R0)*(R-H)/R0*cos(ph) + Ja/(m*R0**2)
         + (2*R**2/R0**2 - 2*H*R/R0**2 + 2*R/R0 + 1 + H**2/R0**2) + JB/(m*R0**2))
M2_41 = -(-(R-H)/R0*cos(ph) + R/R0 + 1 + JB/(m*R0))
M40 = Matrix([[M1_41, M2_41], [M2_41, 1 + JB/(m*R0**2)]])
chk('3.2.41 M1 (as printed)', M1_41 - Md[0, 0], erratum='3.2.41')
chk('3.2.41 M2 (as printed)', M2_41 - Md[0, 1], erratum='3.2.41')
chk('3.2.41 M2 vs row-2 entry', M2_41 - Md[1, 0], erratum='3.2.41')
chk('3.2.40 M22', (1 + JB/(m*R0**2)) - Md[1, 1])
M1_41fix = M1_41.subs(cos(ph), 0) - 2*(R+R0)*(R-H)/R0**2*cos(ph)
M2_41fix = -(-(R-H)/R0*cos(ph) + R/R0 + 1 + JB/(m*R0**2))
chk('3.2.41 M1 with R_o^2 in 1st denominator', M1_41fix - Md[0, 0])
chk('3.2.41 M2 with J_B/(m R_o^2)', M2_41fix - Md[0, 1])
C42 = Matrix([[phd*(R-H)/R0*(R+R0)/R0*sin(ph), -(R-H)/R0*sin(ph)*(phd-thd)], [-thd*(R-H)/R0*sin(ph), 0]])
chk('3.2.42', C42*Matrix([thd, (R+R0)/R0*phd]) - Cqd)
G43 = Matrix([g/R0*((R0+R)/R0*sin(ph-th) + ((R-H)/R0 - ma/m*la/R0)*sin(th)), -g/R0*sin(ph-th)])
chk('3.2.43', G43 - Gd)
chk('3.2.44', Matrix([tau/(m*R0**2), 0]) - S*Matrix([tau, 0]))

# ---- 3.2.45-3.2.49
k1, k3, k4, k5, k6, k7, gam = symbols('k1 k3 k4 k5 k6 k7 gamma', positive=True)
thp, thpp, php, phpp, tauN = symbols("theta' theta'' phi' phi'' tau_N")
sub = {JB: k4*m*R0**2, Ja: k3*m*R0**2, ma: k1*m, la: k5*R0, H: k6*R0, R: k7*R0,
       thd: thp/gam, thdd: thpp/gam**2, phd: php/gam, phdd: phpp/gam**2}
Edim = (S*(Matrix(E) - Matrix([tau, 0]))).applyfunc(lambda e: sp.expand(gam**2*e.subs(sub)))
Edim = Edim.subs(g, R0/gam**2).subs(tau, tauN*m*R0**2/gam**2).applyfunc(sp.expand)
M1_46 = -2*(k7-k6)*(k7+1)*cos(ph) + k3 + 2*k7**2 - 2*k7*k6 + 2*k7 + 1 + k6**2 + k4
M2_46 = -((-k7+k6)*cos(ph) + k7 + 1 + k4)
M45 = Matrix([[M1_46, M2_46], [M2_46, 1 + k4]])
C47 = Matrix([[php*(k7-k6)*(k7+1)*sin(ph), -(k7-k6)*sin(ph)*(php-thp)], [-thp*(k7-k6)*sin(ph), 0]])
G48 = Matrix([(k7+1)*sin(ph-th) + (k7 - k6 - k1*k5)*sin(th), -sin(ph-th)])
t49 = Matrix([tauN, 0])
qpp_v, qp_v = Matrix([thpp, (k7+1)*phpp]), Matrix([thp, (k7+1)*php])
chk('3.2.45-49 (full dimensionless EOM)', M45*qpp_v + C47*qp_v + G48 - t49 - Edim)
Mdl, Cdl, Gdl = split_MCG(Edim + t49, [thp, php], [thpp, phpp])
chk('3.2.45/46 (M)', M45*sp.diag(1, k7+1) - Mdl)
chk('3.2.47 (C q\')', C47*qp_v - Cdl)
chk('3.2.48 (G)', G48 - Gdl)

# ---- 3.3 morphing: small-angle substitution 3.3.1-3.3.5
x = symbols('x')
def approx(e):
    e = sp.expand(sp.expand_trig(e))    # sin(phi-theta) -> sin(phi)cos(theta)-cos(phi)sin(theta)
    return sp.expand(e.subs({sin(ph): ph, cos(ph): 1 - ph**2/2}))
M1_32 = k3 + (1+k6)**2 + k4 - (k7 + k6 + 1 + k7*k6)*ph**2 + (k7+1)**2*ph**2
M2_32 = -(k6 + 1 + k4) - Rational(1, 2)*(k7-k6)*ph**2
C33 = Matrix([[php*(k7-k6)*(k7+1)*ph, -ph*(k7-k6)*(php-thp)], [-thp*(k7-k6)*ph, 0]])
G34 = Matrix([(k7+1)*ph*cos(th) - (1 + k6 + k1*k5)*sin(th), -(ph*cos(th) - sin(th)*(1 - ph**2/2))])
chk('3.3.2 M1', M1_32 - approx(M1_46))
chk('3.3.2 M2', M2_32 - approx(M2_46))
chk('3.3.3', (C33*qp_v - (C47*qp_v).applyfunc(approx)).applyfunc(sp.expand))
chk('3.3.4 row 1', G34[0] - approx(G48[0]), erratum='3.3.4')
chk('3.3.4 row 2', G34[1] - approx(G48[1]))
# the dropped term
chk('3.3.4 row 1 + (k7+1)phi^2/2 sin(theta)', G34[0] + (k7+1)*ph**2/2*sin(th) - approx(G48[0]))

# ---- limit R -> oo with rho = (k7+1) phi fixed: 3.3.6-3.3.9
rho, rhop, rhopp = symbols("rho rho' rho''")
lim_sub = {ph: rho/(k7+1), php: rhop/(k7+1), phpp: rhopp/(k7+1)}
u = symbols('u', positive=True)   # 1/(k7+1), -> 0 as k7 -> oo
def lim(e):
    """The limit k7 -> oo of e with rho fixed: in u = 1/(k7+1) -> 0+, e's Laurent series'
    u**0 term (exact; sympy's limit took ten times as long); a pole left is no limit."""
    e = sp.expand(sp.sympify(e).subs(lim_sub).subs(k7, 1/u - 1))
    s = sp.series(e, u, 0, 1).removeO()
    if s.has(u):
        raise ValueError(f"no finite limit as k7 -> oo: {s}")
    return s
# limit of the approximated equations (what 3.3 does)
E_app = (M45*qpp_v + C47*qp_v + G48 - t49).applyfunc(approx)
E_lim_app = E_app.applyfunc(lim)
# limit of the exact 3.2.45-49 equations
E_lim_exact = (M45*qpp_v + C47*qp_v + G48 - t49).applyfunc(lim)
chk('3.3 limit: approximated vs exact 3.2.45-49 agree', E_lim_app - E_lim_exact)
M36 = Matrix([[k3 + (1+k6)**2 + k4 + rho**2, -(k6 + 1 + k4)], [-(k6 + 1 + k4), 1 + k4]])
C37m = Matrix([[rhop*rho, rhop*thp], [-thp*rhop, 0]])
G38m = Matrix([rho*cos(th) - (1 + k6 + k1*k5)*sin(th), sin(th)])
qpp2, qp2 = Matrix([thpp, rhopp]), Matrix([thp, rhop])
Ml, Cl, Gl = split_MCG(E_lim_exact + t49, [thp, rhop], [thpp, rhopp])
chk('3.3.6', M36 - Ml)
chk('3.3.7 (as printed)', C37m*qp2 - Cl, erratum='3.3.7')
chk('3.3.7 with C12=rho*theta\', C21=-theta\'*rho', Matrix([[rhop*rho, rho*thp], [-thp*rho, 0]])*qp2 - Cl)
chk('3.3.8', G38m - Gl)
chk('3.3.9 (full)', M36*qpp2 + C37m*qp2 + G38m - t49 - E_lim_exact, erratum='3.3.7')
# compare with ball and beam 3.1.49-3.1.52
M49 = Matrix([[k4 + (1+k6)**2 + rho**2 + k3, -k4 - 1 - k6], [-k4 - 1 - k6, k4 + 1]])
C50 = Matrix([[rho*rhop, rho*thp], [-rho*thp, 0]])
G51 = Matrix([rho*cos(th) - (1 + k6 + k1*k5)*sin(th), sin(th)])
chk('claim (3.3.6)-(3.3.9) == (3.1.49)-(3.1.52): M', M36 - M49)
chk('claim (3.3.6)-(3.3.9) == (3.1.49)-(3.1.52): C q\' as printed', (C37m - C50)*qp2, erratum='3.3.7')
chk('claim (3.3.6)-(3.3.9) == (3.1.49)-(3.1.52): G', G38m - G51)
chk('limit of 3.2.45-49 == 3.1.49-52', M49*qpp2 + C50*qp2 + G51 - t49 - E_lim_exact)

summary('3.2 ball and arc + 3.3 morphing')
