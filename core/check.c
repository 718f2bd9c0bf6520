/* check.c — the run's numerical-fault check: every state of a physical
 * stage and every field finite, and every state with a physical range
 * (ABI 1.4 state_range) inside it. One parallel, vectorised pass over all
 * arrays; only a failure pays for the serial scan that names the first
 * bad value (module, state, cell, value, time). run.c calls it every
 * CDM_CHECK_EVERY_MS of simulated time and at every flush (or every step
 * with --check-every-step), sim.c once on the state a run starts from. */
#include <float.h>
#include <math.h>
#include <omp.h>
#include <stddef.h>
#include <string.h>

#include "sim_impl.h"

/* How far beyond a bound a state may lie before it is a fault: round-off
 * of an exact scheme (a Rush-Larsen gate, a conserved pool) stays far
 * inside; module.h documents it with cardem_state_range_fn. */
static double range_slack(double bound)
{
    return 1e-9 * (1.0 + fabs(bound));
}

/* The bounds a state is checked against: its range widened by the slack,
 * clipped to the finite doubles so that NaN and infinities fail the test. */
static void check_bounds(const cdm_instance *in, size_t a, double *lo_s, double *hi_s)
{
    const double lo = in->state_range[2 * a], hi = in->state_range[2 * a + 1];
    *lo_s = fmax(lo - range_slack(lo), -DBL_MAX);
    *hi_s = fmin(hi + range_slack(hi), DBL_MAX);
}

/* Values of v[0..n) outside [lo, hi] (NaN fails both comparisons). */
static size_t count_outside(const double *restrict v, size_t n, double lo, double hi)
{
    size_t bad = 0;
#pragma omp simd reduction(+ : bad)
    for (size_t i = 0; i < n; i++)
        bad += (size_t)!((v[i] >= lo) & (v[i] <= hi));
    return bad;
}

/* The fast pass of the check: are all states of the physical stages and
 * all fields finite and in range? One parallel region, each thread its
 * static share of every array, vectorised comparisons; only a failure pays
 * for the serial scan that names the first bad value. */
static int states_all_ok(const cdm_sim *sim)
{
    size_t total = sim->n_fields * sim->n_cells;
    for (size_t k = 0; k < sim->n_inst; k++)
        for (size_t a = 0; a < sim->inst[k].n_states; a++)
            total += sim->inst[k].states[a].length;
    size_t bad = 0;
#pragma omp parallel num_threads(sim->threads) if (sim->threads > 1 && total > 65536) reduction(+ : bad)
    {
        const size_t me = (size_t)omp_get_thread_num(), nt = (size_t)omp_get_num_threads();
        for (size_t k = 0; k < sim->n_inst; k++) {
            const cdm_instance *in = &sim->inst[k];
            if (in->mod.desc->stage == CARDEM_STAGE_ANALYSIS)
                continue;
            for (size_t a = 0; a < in->n_states; a++) {
                const size_t n = in->states[a].length, i0 = n * me / nt, i1 = n * (me + 1) / nt;
                double lo, hi;
                check_bounds(in, a, &lo, &hi);
                bad += count_outside(in->states[a].data + i0, i1 - i0, lo, hi);
            }
        }
        const size_t n = sim->n_cells, i0 = n * me / nt, i1 = n * (me + 1) / nt;
        for (size_t f = 0; f < sim->n_fields; f++)
            bad += count_outside(sim->fields[f].data + i0, i1 - i0, -DBL_MAX, DBL_MAX);
    }
    return bad == 0;
}

/* A value's unit in a message: "1.5" for a dimensionless "1", "30 mV" else. */
static const char *unit_of(const char *unit)
{
    return unit && strcmp(unit, "1") != 0 ? unit : "";
}

static const char *unit_sep(const char *unit)
{
    return *unit_of(unit) ? " " : "";
}

/* Where a starting state came from, for the message that refuses it. */
static const char *start_origin(const cdm_sim *sim, const cdm_instance *in)
{
    if (sim->opt.restore_file)
        return sim->opt.restore_file;
    if (in->spec->initial_state)
        return in->spec->initial_state;
    return NULL;
}

/* A NaN or an infinity in a state of a physical stage or in a field, or a
 * state beyond its physical range (ABI 1.4 state_range: a gate outside
 * [0, 1], a negative concentration), means the run is lost: say where (the
 * module, the state or field, the cell, the time), and what to try. The
 * states first: they name the module that went wrong, where a field may
 * only carry it on. At the start (at_start: after initial_state and
 * --restore) such a value is bad input, named with the file it came from. */
int cdm_sim_check_states(cdm_sim *sim, double t_ms, int at_start, cdm_err *err)
{
    if (states_all_ok(sim))
        return 0;
    for (size_t k = 0; k < sim->n_inst; k++) {
        const cdm_instance *in = &sim->inst[k];
        if (in->mod.desc->stage == CARDEM_STAGE_ANALYSIS)
            continue; /* observations, NaN until they observe (a cell not yet activated) */
        for (size_t a = 0; a < in->n_states; a++) {
            const cardem_state_array *sa = &in->states[a];
            const double lo = in->state_range[2 * a], hi = in->state_range[2 * a + 1];
            double lo_s, hi_s;
            check_bounds(in, a, &lo_s, &hi_s);
            for (size_t i = 0; i < sa->length; i++) {
                const double v = sa->data[i];
                if (v >= lo_s && v <= hi_s)
                    continue;
                size_t cell = sa->per_cell && i < in->n_cells ? in->cells[i] : i;
                const char *where = sa->per_cell ? "cell" : "index";
                if (at_start) {
                    const char *from = start_origin(sim, in);
                    return cdm_errf(err, CARDEM_ESTATE,
                                    "%s: state '%s' = %.9g%s%s at %s %zu at the start (t = %g ms) is %s [%g, %g]; %s%s%s",
                                    in->name, sa->name, v, unit_sep(sa->unit), unit_of(sa->unit), where, cell, t_ms,
                                    isfinite(v) ? "outside its physical range" : "not finite; its range is", lo, hi,
                                    from ? "the state comes from " : "the module's own initial state is wrong; report it",
                                    from ? from : "", from ? ": start from a state this model wrote" : "");
                }
                if (!isfinite(v))
                    return cdm_errf(err, CARDEM_ENUMERIC,
                                    "%s: state '%s' became %g at %s %zu by t = %g ms; the run is unstable: reduce "
                                    "time.dt_ms or check the parameters (the output holds the run so far)",
                                    in->name, sa->name, v, where, cell, t_ms);
                return cdm_errf(err, CARDEM_ENUMERIC,
                                "%s: state '%s' = %.9g%s%s at %s %zu by t = %g ms is outside its physical range "
                                "[%g, %g]; the run is unstable or the model left its domain: reduce time.dt_ms or "
                                "check the parameters (the output holds the run so far)",
                                in->name, sa->name, v, unit_sep(sa->unit), unit_of(sa->unit), where, cell, t_ms, lo,
                                hi);
            }
        }
    }
    for (size_t f = 0; f < sim->n_fields; f++) {
        const double *v = sim->fields[f].data;
        for (size_t i = 0; i < sim->n_cells; i++)
            if (!isfinite(v[i]))
                return cdm_errf(err, at_start ? CARDEM_ESTATE : CARDEM_ENUMERIC,
                                "field '%s' (written by %s) %s %g at cell %zu %s t = %g ms; %s",
                                sim->fields[f].name, sim->fields[f].writer_desc ? sim->fields[f].writer_desc : "?",
                                at_start ? "is" : "became", v[i], i, at_start ? "at the start," : "by", t_ms,
                                at_start ? "check the starting state (initial_state, --restore) and the parameters"
                                         : "the run is unstable: reduce time.dt_ms or check the parameters (the "
                                           "output holds the run so far)");
    }
    return 0;
}
