/*
 * rice2008_simd_body.h — rice2008_step (rice2008_model.c) on RL cells per
 * vector, included by rice2008_simd.c once per vector width with:
 *   RV        vector of RL doubles (GCC vector extension)
 *   RM        vector of RL signed 64-bit integers (lane masks)
 *   RL        lanes
 *   R_EXP, R_EXPM1, R_POW, R_SQRT   libmvec / intrinsic of that width
 *   R_FN      name of the function defined
 * Not a header to include elsewhere.
 *
 * Every expression is rice2008_rhs's or rice2008_step's in C's evaluation
 * order (the build is ISO C, -ffp-contract=off: no FMA contraction here
 * either), so a lane's bits differ from the scalar step's only through
 * libmvec's exp, expm1 and pow (at most 4 ulp each) in place of libm's.
 * Branches of the scalar code on a state become per-lane selects; those on
 * a parameter stay branches. The source of each formula is at its scalar
 * twin (equation numbers of Rice et al. 2008 repeated here).
 */

/* Lane mask m: b where set, a elsewhere. */
static inline RV R_(sel)(RM m, RV a, RV b)
{
    return (RV)(((RM)b & m) | ((RM)a & ~m));
}

static inline RV R_(splat)(double x)
{
    RV r;
    for (int l = 0; l < RL; ++l)
        r[l] = x;
    return r;
}

/* The sign bit of every lane. */
static inline RM R_(sign_bits)(void)
{
    RM m;
    for (int l = 0; l < RL; ++l)
        m[l] = (long long)(1ULL << 63);
    return m;
}

/* copysign(x, s) and fabs(x) by the sign bit, as libm's. */
static inline RV R_(copysign)(RV x, RV s)
{
    const RM sign = R_(sign_bits)();
    return (RV)(((RM)x & ~sign) | ((RM)s & sign));
}

static inline RV R_(fabs)(RV x)
{
    return (RV)((RM)x & ~R_(sign_bits)());
}

/* fmin / fmax for non-NaN operands (a NaN state is reported by the module
 * through SL or F_active either way). */
static inline RV R_(min)(RV a, RV b)
{
    return R_(sel)((RM)(b < a), a, b);
}

static inline RV R_(max)(RV a, RV b)
{
    return R_(sel)((RM)(b > a), a, b);
}

static inline int R_(any)(RM m)
{
    long long acc = 0;
    for (int l = 0; l < RL; ++l)
        acc |= m[l];
    return acc != 0;
}

static inline RV R_(load)(const double *x)
{
    RV r;
    __builtin_memcpy(&r, x, sizeof r);
    return r;
}

static inline void R_(store)(double *x, RV r)
{
    __builtin_memcpy(x, &r, sizeof r);
}

/* relax(): exact solution over dt of y' = b - a y, a and b frozen; lanes
 * with a <= 0 (or NaN) take y + b dt, as the scalar. em1 = expm1(-a dt). */
static inline RV R_(relax_em1)(RV y, RV a, RV b, double dt, RM pos, RV em1)
{
    const RV a_safe = R_(sel)(pos, R_(splat)(1.0), a);
    const RV exact = y + (b - a_safe * y) * (-em1) / a_safe;
    return R_(sel)(pos, y + b * dt, exact);
}

static inline RV R_(relax)(RV y, RV a, RV b, double dt)
{
    const RM pos = (RM)(a > 0.0);
    return R_(relax_em1)(y, a, b, dt, pos, R_EXPM1(-a * dt));
}

/* overlap() of rice2008_model.c, eqs. 42-46, SL limited to [SLmin, SLmax]. */
static inline void R_(overlap)(const double *v, RV SL, RV *sovf_thick, RV *sovf_thin)
{
    SL = R_(sel)((RM)(SL < v[RICE2008_P_SLMIN]), SL, R_(splat)(v[RICE2008_P_SLMIN]));
    SL = R_(sel)((RM)(SL > v[RICE2008_P_SLMAX]), SL, R_(splat)(v[RICE2008_P_SLMAX]));
    const double lthick = v[RICE2008_P_LEN_THICK], lthin = v[RICE2008_P_LEN_THIN];
    const double lhbare = v[RICE2008_P_LEN_HBARE];
    const RV sovr_ze = R_(min)(R_(splat)(0.5 * lthick), 0.5 * SL);                 /* eq. 42 */
    const RV sovr_cle = R_(max)(0.5 * SL - (SL - lthin), R_(splat)(0.5 * lhbare));  /* eq. 43 */
    const RV len_sovr = sovr_ze - sovr_cle;                                         /* eq. 44 */
    *sovf_thick = 2.0 * len_sovr / (lthick - lhbare);                               /* eq. 45 */
    *sovf_thin = len_sovr / lthin;                                                  /* eq. 46 */
}

/* rice2008_trop_tot_uM, eqs. 36-37 and 56. */
static inline RV R_(trop_tot)(const rice2008_params *p, RV thin, RV L, RV H, RV prer, RV postr)
{
    const RV frac_sbxb = (prer + postr) / p->XBmax;
    return p->v[RICE2008_P_TROP_CONC] *
           ((1.0 - thin) * L + thin * (frac_sbxb * H + (1.0 - frac_sbxb) * L));
}

void R_FN(const rice2008_params *p, const rice2008_simd_io *io, size_t at, size_t n_groups,
          double dt_ms)
{
    const double *v = p->v;
    const double x0 = v[RICE2008_P_X_0], psi = v[RICE2008_P_XPSI];
    const int mode = p->mode;
    const int collagen = v[RICE2008_P_COLLAGEN] != 0.0;
    const int hb_strain = v[RICE2008_P_HBMDC] != 0.0;
    const double pcon_pexp_t = v[RICE2008_P_PCON_T] * v[RICE2008_P_PEXP_T];
    const double pcon_pexp_c = v[RICE2008_P_PCON_C] * v[RICE2008_P_PEXP_C];
    const double K_se = mode == RICE2008_MODE_ISOMETRIC_SE ? v[RICE2008_P_KSE] : 0.0;
    const double half_dt = 0.5 * dt_ms;
    /* Constant part of the SL step's denominator, in the scalar's order. */
    const double sl_den0 = v[RICE2008_P_MASS] + 0.5 * dt_ms * v[RICE2008_P_VISC];
    const double sl_den_k = 0.25 * dt_ms * dt_ms;
    const double cell_len = v[RICE2008_P_CELL_REST_LENGTH], sl_cell = v[RICE2008_P_SL_CELL_REST];
    RM bad = (RM)(R_(splat)(0.0) != 0.0); /* lanes with a non-finite SL or F */

    for (size_t grp = 0; grp < n_groups; ++grp) {
        const size_t g = at + grp * RL;
        double ca_buf[RL];
        for (int l = 0; l < RL; ++l)
            ca_buf[l] = 1000.0 * io->Cai_mM[io->cells[g + l]];
        const RV Ca = R_(load)(ca_buf);
        const RV SL = R_(load)(io->y[RICE2008_SL] + g);
        const RV intf = R_(load)(io->y[RICE2008_INTF] + g);
        const RV L = R_(load)(io->y[RICE2008_TRPNCAL] + g);
        const RV H = R_(load)(io->y[RICE2008_TRPNCAH] + g);
        const RV N_noxb = R_(load)(io->y[RICE2008_N_NOXB] + g);
        const RV P_noxb = R_(load)(io->y[RICE2008_P_NOXB] + g);
        const RV N = R_(load)(io->y[RICE2008_N] + g);
        const RV prer = R_(load)(io->y[RICE2008_XBPRER] + g);
        const RV postr = R_(load)(io->y[RICE2008_XBPOSTR] + g);
        const RV xprer = R_(load)(io->y[RICE2008_XXBPRER] + g);
        const RV xpostr = R_(load)(io->y[RICE2008_XXBPOSTR] + g);
        const RV released = R_(load)(io->released + g);

        RV thick, thin;
        R_(overlap)(v, SL, &thick, &thin);
        const RV trop0 = R_(trop_tot)(p, thin, L, H, prer, postr);

        /* rice2008_rhs: troponin rates (eqs. 1-2). */
        const RV konCa = p->konT * Ca;
        const RV k_trpnL = konCa + p->koffLT;
        const RV k_trpnH = konCa + p->koffHT;
        /* Thin filament regulation, eqs. 9-13. */
        const RV trop_reg = R_(max)((1.0 - thin) * L + thin * H, R_(splat)(1e-300));
        const RV permtot = R_SQRT(1.0 / (1.0 + R_POW(v[RICE2008_P_PERM50] / trop_reg,
                                                     R_(splat)(v[RICE2008_P_NPERM]))));
        const RV inprmt = R_(min)(1.0 / permtot, R_(splat)(100.0));
        const RV kn_pT = p->kn_pQ * permtot;
        const RV kp_nT = p->kp_nQ * inprmt;
        /* Crossbridge rates, eqs. 18-25. */
        const double fappT = p->fappT;
        const RV gappT = p->gappQ * (1.0 + (1.0 - thick) * v[RICE2008_P_GSLMOD]);
        const RV xr = xprer / x0;
        const RV hfmd = R_EXP(-R_(copysign)(R_(splat)(1.0), xprer) * v[RICE2008_P_HFMDC] * xr * xr);
        const RV hfT = p->hfQ * hfmd;
        const RV dx = (xpostr - x0) / x0;
        /* hbmdc = 0 (the default): exp(+-0 dx^2) = 1 exactly, as libm's. */
        const RV hbmd = hb_strain ? R_EXP(R_(copysign)(R_(splat)(1.0), xpostr - x0) *
                                          v[RICE2008_P_HBMDC] * dx * dx)
                                  : R_(splat)(1.0);
        const RV hbT = p->hbQ * hbmd;
        const RV sigma = R_(sel)((RM)(xpostr < x0), R_(splat)(v[RICE2008_P_SIGMAN]),
                                 R_(splat)(v[RICE2008_P_SIGMAP]));
        const RV gxbT = p->gxbQ * R_EXP(sigma * dx * dx);

        /* Forces, eqs. 35, 47-49, 51-53. */
        const RV F_active0 = thick * (xprer * prer + xpostr * postr) / p->Fnordv;
        const RV d_rest = SL - v[RICE2008_P_SL_REST];
        const RV e_t = R_EXP(v[RICE2008_P_PEXP_T] * R_(fabs)(d_rest));
        RV F_passive = R_(copysign)(v[RICE2008_P_PCON_T] * (e_t - 1.0), d_rest);
        RV k_pass = pcon_pexp_t * e_t;
        if (collagen) {
            const RM above = (RM)(SL > v[RICE2008_P_SL_C]);
            if (R_(any)(above)) {
                const RV ec = R_EXP(v[RICE2008_P_PEXP_C] * (SL - v[RICE2008_P_SL_C]));
                F_passive = R_(sel)(above, F_passive, F_passive + v[RICE2008_P_PCON_C] * (ec - 1.0));
                k_pass = R_(sel)(above, k_pass, k_pass + pcon_pexp_c * ec);
            }
        }
        RM moves;
        RV F_afterload;
        if (mode == RICE2008_MODE_ISOMETRIC_SE) {
            moves = (RM)(R_(splat)(0.0) == 0.0);
            F_afterload = v[RICE2008_P_KSE] * (v[RICE2008_P_SL0] - SL);
        } else if (mode == RICE2008_MODE_ISOTONIC) {
            moves = (RM)(released != 0.0);
            F_afterload = R_(sel)(moves, R_(splat)(0.0), R_(splat)(v[RICE2008_P_F_AFTERLOAD]));
        } else {
            moves = (RM)(R_(splat)(0.0) != 0.0);
            F_afterload = R_(splat)(0.0);
        }
        const RV dintf_explicit = -F_active0 - F_passive + p->F_preload;
        const RV d_intf = R_(sel)(moves, R_(splat)(0.0), dintf_explicit + F_afterload);

        /* Duty fractions and strain rates, eqs. 29-32. */
        const RV den = fappT * hfT + gxbT * hfT + gxbT * gappT + hbT * fappT + hbT * gappT +
                       gxbT * fappT;
        const RV duty_prer = (hbT * fappT + gxbT * fappT) / den;
        const RV duty_postr = fappT * hfT / den;
        const RV k_xprer = psi / duty_prer * (fappT + hbT);
        const RV k_xpostr = psi / duty_postr * hfT;

        /* rice2008_step: troponin, the NoXB pair, N, XBPreR, XBPostR. */
        const RV L1 = R_(relax)(L, k_trpnL, konCa, dt_ms);
        const RV H1 = R_(relax)(H, k_trpnH, konCa, dt_ms);
        const RV S = N_noxb + P_noxb;
        const RV k_np = kn_pT + kp_nT; /* one expm1 for the two relaxations at this rate */
        const RM k_np_pos = (RM)(k_np > 0.0);
        const RV em1_np = R_EXPM1(-k_np * dt_ms);
        const RV P_noxb1 = R_(relax_em1)(P_noxb, k_np, kn_pT * S, dt_ms, k_np_pos, em1_np);
        const RV N_noxb1 = S - P_noxb1;
        const RV N1 = R_(relax_em1)(N, k_np, kp_nT * (1.0 - prer - postr), dt_ms, k_np_pos, em1_np);
        const RV prer1 = R_(relax)(prer, fappT + gappT + hfT,
                                   fappT * (1.0 - N - postr) + hbT * postr, dt_ms);
        const RV postr1 = R_(relax)(postr, hbT + gxbT, hfT * prer, dt_ms);

        /* SL and intf (eqs. 50-53), trapezoidal in the spring-damper. */
        RV SL1 = SL, intf1 = intf, vel = R_(splat)(0.0);
        if (mode != RICE2008_MODE_ISOSARCOMETRIC) {
            const RV K = k_pass + K_se;
            const RM inside = (RM)(SL > v[RICE2008_P_SLMIN]) & (RM)(SL <= v[RICE2008_P_SLMAX]);
            RV s = R_(sel)(inside, R_(splat)(0.0),
                           dt_ms * (intf + half_dt * d_intf - v[RICE2008_P_VISC] *
                                                                  (SL - v[RICE2008_P_SL0])) /
                               (sl_den0 + sl_den_k * K));
            RV SLm = SL + s;
            SLm = R_(sel)((RM)(SLm > v[RICE2008_P_SLMAX]), SLm, R_(splat)(v[RICE2008_P_SLMAX]));
            SLm = R_(sel)((RM)(SLm < v[RICE2008_P_SLMIN]), SLm, R_(splat)(v[RICE2008_P_SLMIN]));
            s = SLm - SL;
            SL1 = R_(sel)(moves, SL, SLm);
            intf1 = R_(sel)(moves, intf, intf + dt_ms * (d_intf - 0.5 * K * s));
            vel = R_(sel)(moves, vel, s / dt_ms);
        }

        /* Strains (eqs. 29-30) with the step's mean SL velocity. */
        const RV c_prer = k_xprer / (fappT + hbT);
        const RV xprer1 = R_(relax)(xprer, k_xprer, 0.5 * vel + c_prer * hbT * (xpostr - x0), dt_ms);
        const RV xpostr1 = R_(relax)(xpostr, k_xpostr, 0.5 * vel + k_xpostr * (xprer + x0), dt_ms);

        /* Force after the step, release latch, troponin uptake. */
        RV thick1, thin1;
        R_(overlap)(v, SL1, &thick1, &thin1);
        const RV F = thick1 * (xprer1 * prer1 + xpostr1 * postr1) / p->Fnordv;
        /* The latch as the module stores it: 0 or 1. */
        RM latched = (RM)(released != 0.0);
        if (mode == RICE2008_MODE_ISOTONIC)
            latched |= (RM)(F >= v[RICE2008_P_F_AFTERLOAD]);
        const RV released1 = R_(sel)(latched, R_(splat)(0.0), R_(splat)(1.0));
        const RV trop1 = R_(trop_tot)(p, thin1, L1, H1, prer1, postr1);
        const RV J = 1e-3 * (trop1 - trop0) / dt_ms;
        bad |= ~((RM)(SL1 - SL1 == 0.0) & (RM)(F - F == 0.0)); /* not finite */

        R_(store)(io->y[RICE2008_SL] + g, SL1);
        R_(store)(io->y[RICE2008_INTF] + g, intf1);
        R_(store)(io->y[RICE2008_TRPNCAL] + g, L1);
        R_(store)(io->y[RICE2008_TRPNCAH] + g, H1);
        R_(store)(io->y[RICE2008_N_NOXB] + g, N_noxb1);
        R_(store)(io->y[RICE2008_P_NOXB] + g, P_noxb1);
        R_(store)(io->y[RICE2008_N] + g, N1);
        R_(store)(io->y[RICE2008_XBPRER] + g, prer1);
        R_(store)(io->y[RICE2008_XBPOSTR] + g, postr1);
        R_(store)(io->y[RICE2008_XXBPRER] + g, xprer1);
        R_(store)(io->y[RICE2008_XXBPOSTR] + g, xpostr1);
        R_(store)(io->released + g, released1);
        R_(store)(io->J_state + g, J);
        /* Fields (rice_write_cell of rice2008.c). */
        const RV L_cell = cell_len * SL1 / sl_cell;
        for (int l = 0; l < RL; ++l) {
            const size_t c = io->cells[g + l];
            io->F_active[c] = F[l];
            io->SL_um[c] = SL1[l];
            io->L_cell_um[c] = L_cell[l];
            io->J_trpn[c] = J[l];
        }
        if (grp + RICE2008_PREFETCH_GROUPS < n_groups)
        {
            const size_t ahead = g + RICE2008_PREFETCH_GROUPS * RL;
            for (int s = 0; s < RICE2008_N_STATES; ++s)
                __builtin_prefetch(io->y[s] + ahead, 1);
            __builtin_prefetch(io->released + ahead, 1);
            __builtin_prefetch(io->J_state + ahead, 1);
        }
    }
    if (R_(any)(bad))
        __atomic_store_n(io->nonfinite, 1, __ATOMIC_RELAXED);
}
