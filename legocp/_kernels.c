/* legocp._kernels: the compiled loops of legocp, as one small CPython extension.
 *
 * Why C and not numba: numba compiled these kernels at the first call of every fresh
 * install (about 11 s for 19 kernels, paid out of the first solve's search budget), and its
 * cache cannot be shipped or built at install time.  setuptools compiles this file during
 * `pip install -e .`, so the first run is as fast as every later one.
 *
 * Conventions.  Every array arrives through the buffer protocol ("y*" read-only, "w*"
 * writable; both insist on C-contiguous memory).  The thin Python wrappers (legocp/warm/
 * merge.py, legocp/retile.py, legocp/graphs.py, legocp/bounds.py) choose the dtypes; this
 * file re-checks every buffer's byte length against the sizes it is told, so a wrong dtype
 * raises ValueError instead of reading out of bounds.  Owner grids are int32 (X, Y, Z) in
 * C order, brick fields int32, flags one byte (numpy bool), work arrays int64/float64.
 *
 * Random numbers reproduce numba's np.random exactly (MT19937 seeded like
 * np.random.seed(int), numba's random() and randint(n)), so the layouts are bit-identical
 * to those of the numba kernels they replace.
 *
 * Long loops work in slices: merge_step() does at most `budget` units of work and returns,
 * keeping its whole state in arrays owned by the caller, so the Python driver can report
 * progress and let a pending KeyboardInterrupt (or SIGTERM turned into an exception) raise
 * between slices.  Slicing never changes the result.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ------------------------------------------------------------------------------------ */
/* buffers */

static int
check_len(Py_buffer *b, Py_ssize_t count, Py_ssize_t item, const char *name)
{
    if (b->len != count * item) {
        PyErr_Format(PyExc_ValueError, "_kernels: %s has %zd bytes, expected %zd x %zd",
                     name, b->len, count, item);
        return 0;
    }
    return 1;
}

#define NBUF 24
typedef struct { Py_buffer b[NBUF]; int n; } bufset;

static void
release_all(bufset *s)
{
    for (int i = 0; i < NBUF; i++)
        if (s->b[i].obj != NULL)
            PyBuffer_Release(&s->b[i]);
}

/* ------------------------------------------------------------------------------------ */
/* MT19937, as numba's _random.c and its np.random.random / np.random.randint */

#define MT_N 624
#define MT_M 397

typedef struct { uint32_t *mt; uint32_t *index; } rng_t; /* state lives in a (625,) uint32 */

static void
rng_seed(rng_t r, uint32_t seed)
{
    for (int pos = 0; pos < MT_N; pos++) {
        r.mt[pos] = seed;
        seed = (uint32_t)(1812433253U * (seed ^ (seed >> 30)) + (uint32_t)pos + 1U);
    }
    *r.index = MT_N;
}

static void
rng_shuffle(uint32_t *mt)
{
    const uint32_t UP = 0x80000000U, LO = 0x7fffffffU, A = 0x9908b0dfU;
    uint32_t y;
    int i;
    for (i = 0; i < MT_N - MT_M; i++) {
        y = (mt[i] & UP) | (mt[i + 1] & LO);
        mt[i] = mt[i + MT_M] ^ (y >> 1) ^ ((uint32_t)(-(int32_t)(y & 1)) & A);
    }
    for (; i < MT_N - 1; i++) {
        y = (mt[i] & UP) | (mt[i + 1] & LO);
        mt[i] = mt[i + (MT_M - MT_N)] ^ (y >> 1) ^ ((uint32_t)(-(int32_t)(y & 1)) & A);
    }
    y = (mt[MT_N - 1] & UP) | (mt[0] & LO);
    mt[MT_N - 1] = mt[MT_M - 1] ^ (y >> 1) ^ ((uint32_t)(-(int32_t)(y & 1)) & A);
}

static inline uint32_t
rng_u32(rng_t r)
{
    if (*r.index >= MT_N) {
        rng_shuffle(r.mt);
        *r.index = 0;
    }
    uint32_t y = r.mt[(*r.index)++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= y >> 18;
    return y;
}

static inline double
rng_random(rng_t r)
{
    uint32_t a = rng_u32(r) >> 5, b = rng_u32(r) >> 6;
    return ((double)a * 67108864.0 + (double)b) / 9007199254740992.0;
}

/* np.random.randint(n) for 1 <= n < 2**32: masked rejection on the low bits; n == 1 draws
 * nothing (numba's special case). */
static inline int64_t
rng_randint(rng_t r, int64_t n)
{
    if (n <= 1)
        return 0;
    uint64_t nm1 = (uint64_t)(n - 1);
    int nbits = 64 - __builtin_clzll(nm1);
    uint32_t mask = nbits >= 32 ? 0xffffffffU : ((1U << nbits) - 1U);
    for (;;) {
        int64_t v = (int64_t)(rng_u32(r) & mask);
        if (v < n)
            return v;
    }
}

/* ------------------------------------------------------------------------------------ */
/* Algorithm 1's merge loop (legocp.warm.merge) */

#define W_INNER (64 * 64)
#define W_ATTACH 64
#define W_ADJ 1
#define MODE_RANDOM 1

typedef struct {
    int32_t *own;
    int64_t X, Y, Z;
    int32_t *bx, *by, *bz, *bsx, *bsy;
    uint8_t *alive, *border, *active, *queued;
    const int8_t *pref;
    const int32_t *partners;
    int64_t nshapes;
    const uint8_t *legal;
    int64_t nlegal; /* legal is (nlegal, nlegal) */
    uint64_t *blab; /* per-brick allowed colours (bit mask, AND of its cells); NULL: none */
    double *keys;
    int32_t *vals; /* heap values: brick ids (int32 halves the heap of a 27M-voxel grid) */
    int64_t n, mode;
    rng_t rng;
} merger;

#define OWN(m, x, y, z) ((m)->own[((int64_t)(x) * (m)->Y + (y)) * (m)->Z + (z)])

static inline int
add_distinct(int64_t *buf, int count, int64_t v)
{
    for (int k = 0; k < count; k++)
        if (buf[k] == v)
            return count;
    buf[count] = v;
    return count + 1;
}

static int
attach_degree(merger *m, int64_t i, int64_t *buf)
{
    int64_t z = m->bz[i];
    int count = 0;
    for (int dz = -1; dz <= 1; dz += 2) {
        int64_t zz = z + dz;
        if (zz < 0 || zz >= m->Z)
            continue;
        for (int64_t x = m->bx[i]; x < m->bx[i] + m->bsx[i]; x++)
            for (int64_t y = m->by[i]; y < m->by[i] + m->bsy[i]; y++) {
                int32_t o = OWN(m, x, y, zz);
                if (o >= 0)
                    count = add_distinct(buf, count, o);
            }
    }
    return count;
}

/* distinct bricks sharing an edge with brick i in its layer, written to buf */
static int
layer_neighbours(merger *m, int64_t i, int64_t *buf)
{
    int64_t z = m->bz[i];
    int64_t x0 = m->bx[i], y0 = m->by[i], x1 = x0 + m->bsx[i], y1 = y0 + m->bsy[i];
    int count = 0;
    for (int64_t y = y0; y < y1; y++) {
        if (x0 - 1 >= 0 && OWN(m, x0 - 1, y, z) >= 0)
            count = add_distinct(buf, count, OWN(m, x0 - 1, y, z));
        if (x1 < m->X && OWN(m, x1, y, z) >= 0)
            count = add_distinct(buf, count, OWN(m, x1, y, z));
    }
    for (int64_t x = x0; x < x1; x++) {
        if (y0 - 1 >= 0 && OWN(m, x, y0 - 1, z) >= 0)
            count = add_distinct(buf, count, OWN(m, x, y0 - 1, z));
        if (y1 < m->Y && OWN(m, x, y1, z) >= 0)
            count = add_distinct(buf, count, OWN(m, x, y1, z));
    }
    return count;
}

/* Equation 1: larger for better anchored bricks */
static int64_t
anchoring(merger *m, int64_t i, int64_t *buf)
{
    int64_t inner = m->border[i] ? 0 : 1;
    int64_t at = attach_degree(m, i, buf);
    int64_t adj = layer_neighbours(m, i, buf);
    return inner * W_INNER + at * W_ATTACH + adj * W_ADJ;
}

/* footprint of bricks i and j when they share a whole side; *usx = 0 otherwise */
static inline void
brick_union(merger *m, int64_t i, int64_t j, int64_t *ux, int64_t *uy, int64_t *usx,
            int64_t *usy)
{
    int32_t *bx = m->bx, *by = m->by, *bsx = m->bsx, *bsy = m->bsy;
    if (by[i] == by[j] && bsy[i] == bsy[j]) {
        if (bx[j] == bx[i] + bsx[i] || bx[i] == bx[j] + bsx[j]) {
            *ux = bx[i] < bx[j] ? bx[i] : bx[j];
            *uy = by[i];
            *usx = bsx[i] + bsx[j];
            *usy = bsy[i];
            return;
        }
    }
    if (bx[i] == bx[j] && bsx[i] == bsx[j]) {
        if (by[j] == by[i] + bsy[i] || by[i] == by[j] + bsy[j]) {
            *ux = bx[i];
            *uy = by[i] < by[j] ? by[i] : by[j];
            *usx = bsx[i];
            *usy = bsy[i] + bsy[j];
            return;
        }
    }
    *ux = *uy = *usx = *usy = 0;
}

/* the queue serves the smallest key first; the perturbation in [0, 1) breaks ties */
static inline double
merge_key(merger *m, int64_t i, int64_t *buf)
{
    if (m->mode == MODE_RANDOM)
        return rng_random(m->rng);
    return (double)anchoring(m, i, buf) + rng_random(m->rng);
}

static inline int64_t
heap_push(double *keys, int32_t *vals, int64_t size, double key, int64_t val)
{
    int64_t i = size;
    keys[i] = key;
    vals[i] = (int32_t)val;
    while (i > 0) {
        int64_t p = (i - 1) >> 1;
        if (keys[p] <= keys[i])
            break;
        double tk = keys[p]; keys[p] = keys[i]; keys[i] = tk;
        int32_t tv = vals[p]; vals[p] = vals[i]; vals[i] = tv;
        i = p;
    }
    return size + 1;
}

static inline int64_t
heap_pop(double *keys, int32_t *vals, int64_t *size)
{
    int64_t val = vals[0];
    int64_t sz = --(*size);
    keys[0] = keys[sz];
    vals[0] = vals[sz];
    int64_t i = 0;
    for (;;) {
        int64_t left = 2 * i + 1;
        if (left >= sz)
            break;
        int64_t c = left;
        if (left + 1 < sz && keys[left + 1] < keys[left])
            c = left + 1;
        if (keys[i] <= keys[c])
            break;
        double tk = keys[c]; keys[c] = keys[i]; keys[i] = tk;
        int32_t tv = vals[c]; vals[c] = vals[i]; vals[i] = tv;
        i = c;
    }
    return val;
}

/* Serve brick v of partner shape (pa, pb): absorb one feasible queued neighbour. */
static void
serve(merger *m, int64_t v, int64_t pa, int64_t pb, int64_t *size)
{
    int64_t nbrs[64], cand[64], buf[64];
    double score[64];
    int64_t ux, uy, usx, usy;
    int32_t *bsx = m->bsx, *bsy = m->bsy;
    m->queued[v] = 0;
    int nn = layer_neighbours(m, v, nbrs);
    /* filter 1: feasibility */
    int nc = 0;
    for (int k = 0; k < nn; k++) {
        int64_t j = nbrs[k];
        if (!((bsx[j] == pa && bsy[j] == pb) || (bsx[j] == pb && bsy[j] == pa)))
            continue;
        if (!m->queued[j]) /* served already this shape (or never queued) */
            continue;
        if (m->blab != NULL && (m->blab[v] & m->blab[j]) == 0)
            continue; /* no colour both allow: they cannot share a brick */
        brick_union(m, v, j, &ux, &uy, &usx, &usy);
        if (usx == 0 || usx >= m->nlegal || usy >= m->nlegal || !m->legal[usx * m->nlegal + usy])
            continue;
        cand[nc++] = j;
    }
    if (nc == 0)
        return;
    /* filter 2: priority (OP: best anchored neighbour; random mode: random priorities) */
    double best = -INFINITY;
    for (int k = 0; k < nc; k++) {
        if (m->mode == MODE_RANDOM)
            score[k] = rng_random(m->rng);
        else
            score[k] = (double)anchoring(m, cand[k], buf);
        if (score[k] > best)
            best = score[k];
    }
    int cnt = 0;
    for (int k = 0; k < nc; k++)
        if (score[k] == best)
            cand[cnt++] = cand[k];
    nc = cnt;
    /* filter 3: the layer's preferred direction for the merged brick's long side */
    if (nc > 1) {
        int d = m->pref[m->bz[v]];
        int64_t keep[64];
        cnt = 0;
        for (int k = 0; k < nc; k++) {
            brick_union(m, v, cand[k], &ux, &uy, &usx, &usy);
            if (usx == usy || (d == 0 && usx > usy) || (d == 1 && usy > usx))
                keep[cnt++] = cand[k];
        }
        if (cnt > 0) {
            for (int k = 0; k < cnt; k++)
                cand[k] = keep[k];
            nc = cnt;
        }
    }
    /* filter 4: random */
    int64_t j = nc == 1 ? cand[0] : cand[rng_randint(m->rng, nc)];
    brick_union(m, v, j, &ux, &uy, &usx, &usy);
    int64_t z = m->bz[j];
    for (int64_t x = m->bx[j]; x < m->bx[j] + bsx[j]; x++)
        for (int64_t y = m->by[j]; y < m->by[j] + bsy[j]; y++)
            OWN(m, x, y, z) = (int32_t)v;
    m->alive[j] = 0;
    m->border[v] = m->border[v] || m->border[j];
    if (m->blab != NULL)
        m->blab[v] &= m->blab[j];
    m->bx[v] = (int32_t)ux;
    m->by[v] = (int32_t)uy;
    m->bsx[v] = (int32_t)usx;
    m->bsy[v] = (int32_t)usy;
    m->queued[v] = 1;
    *size = heap_push(m->keys, m->vals, *size, merge_key(m, v, buf), v);
}

static double
monotonic_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A slice ends after `budget` units or, checked every 256 units, at the deadline: units
 * differ in cost (queueing a brick is cheap, serving one on a 27M-brick heap is not), so
 * a unit count alone cannot bound a slice's duration. */
#define SLICE_OVER(work, budget, deadline) \
    ((work) >= (budget) || (((work) & 255) == 255 && monotonic_seconds() > (deadline)))

/* state vector st (int64, 8): */
#define ST_SHAPE 0  /* partner shape being processed */
#define ST_PHASE 1  /* 0 filling the queue, 1 serving it, 2 finished */
#define ST_NEXT 2   /* next brick to enqueue (phase 0) */
#define ST_SIZE 3   /* heap size */
#define ST_SEEDED 4 /* rng seeded */
#define ST_POPS 5   /* pops in this shape (progress) */
#define ST_PUSHES 6 /* pushes in this shape (progress) */
#define ST_LEN 8

static const char merge_step_doc[] =
    "merge_step(own, shape, bx, by, bz, bsx, bsy, alive, border, active, queued, pref,\n"
    "           partners, legal, blab, st, keys, vals, rng, mode, seed, budget, seconds)\n"
    "           -> bool\n\n"
    "At most `budget` units (a brick queued or served) of Algorithm 1's merge loop, and\n"
    "about `seconds` of it; True when the last partner shape is done.  All state lives in\n"
    "the arrays, so how the work is sliced does not change the result.";

static PyObject *
merge_step(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    PyObject *blab_obj;
    Py_ssize_t X, Y, Z;
    long long mode, seed, budget;
    double seconds;
    if (!PyArg_ParseTuple(args, "w*(nnn)w*w*w*w*w*w*w*y*w*y*y*y*Ow*w*w*w*LLLd",
                          &b[0], &X, &Y, &Z, &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7],
                          &b[8], &b[9], &b[10], &b[11], &b[12], &blab_obj, &b[13], &b[14],
                          &b[15], &b[16], &mode, &seed, &budget, &seconds)) {
        release_all(&bs);
        return NULL;
    }
    merger m;
    int64_t n = b[1].len / 4;
    int ok = check_len(&b[0], X * Y * Z, 4, "own");
    for (int k = 1; ok && k <= 5; k++)
        ok = check_len(&b[k], n, 4, "brick field");
    for (int k = 6; ok && k <= 9; k++)
        ok = check_len(&b[k], n, 1, "brick flags");
    ok = ok && check_len(&b[10], Z, 1, "pref") && check_len(&b[14], 2 * n + 1, 8, "keys")
         && check_len(&b[15], 2 * n + 1, 4, "vals") && check_len(&b[16], 625, 4, "rng")
         && check_len(&b[13], ST_LEN, 8, "st");
    if (ok && b[11].len % 8 != 0) {
        PyErr_SetString(PyExc_ValueError, "_kernels: partners must be (k, 2) int32");
        ok = 0;
    }
    int64_t nl = 0;
    while (nl * nl < b[12].len)
        nl++;
    if (ok && nl * nl != b[12].len) {
        PyErr_SetString(PyExc_ValueError, "_kernels: legal must be square, one byte per entry");
        ok = 0;
    }
    m.blab = NULL;
    if (ok && blab_obj != Py_None) {
        if (PyObject_GetBuffer(blab_obj, &b[17], PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0)
            ok = 0;
        else if (!check_len(&b[17], n, 8, "blab"))
            ok = 0;
        else
            m.blab = (uint64_t *)b[17].buf;
    }
    if (!ok) {
        release_all(&bs);
        return NULL;
    }
    m.own = (int32_t *)b[0].buf;
    m.X = X; m.Y = Y; m.Z = Z;
    m.bx = (int32_t *)b[1].buf; m.by = (int32_t *)b[2].buf; m.bz = (int32_t *)b[3].buf;
    m.bsx = (int32_t *)b[4].buf; m.bsy = (int32_t *)b[5].buf;
    m.alive = (uint8_t *)b[6].buf; m.border = (uint8_t *)b[7].buf;
    m.active = (uint8_t *)b[8].buf; m.queued = (uint8_t *)b[9].buf;
    m.pref = (const int8_t *)b[10].buf;
    m.partners = (const int32_t *)b[11].buf;
    m.nshapes = b[11].len / 8;
    m.legal = (const uint8_t *)b[12].buf;
    m.nlegal = nl;
    int64_t *st = (int64_t *)b[13].buf;
    m.keys = (double *)b[14].buf;
    m.vals = (int32_t *)b[15].buf;
    m.rng.mt = (uint32_t *)b[16].buf;
    m.rng.index = m.rng.mt + MT_N;
    m.n = n;
    m.mode = mode;

    int64_t buf[64];
    if (!st[ST_SEEDED]) {
        rng_seed(m.rng, (uint32_t)seed);
        st[ST_SEEDED] = 1;
    }
    int64_t work = 0;
    double deadline = monotonic_seconds() + seconds;
    /* without the GIL: the brick bound's thread (legocp.bounds.BackgroundBound), started
     * before the warm start, runs its Python and numpy parts meanwhile */
    Py_BEGIN_ALLOW_THREADS
    while (st[ST_PHASE] != 2 && !SLICE_OVER(work, budget, deadline)) {
        if (st[ST_SHAPE] >= m.nshapes) {
            st[ST_PHASE] = 2;
            break;
        }
        if (st[ST_PHASE] == 0) {
            int64_t i = st[ST_NEXT], size = st[ST_SIZE];
            for (; i < n && !SLICE_OVER(work, budget, deadline); i++, work++) {
                m.queued[i] = m.alive[i] && m.active[i];
                if (m.queued[i]) {
                    size = heap_push(m.keys, m.vals, size, merge_key(&m, i, buf), i);
                    st[ST_PUSHES]++;
                }
            }
            st[ST_NEXT] = i;
            st[ST_SIZE] = size;
            if (i >= n)
                st[ST_PHASE] = 1;
            continue;
        }
        int64_t pa = m.partners[2 * st[ST_SHAPE]], pb = m.partners[2 * st[ST_SHAPE] + 1];
        int64_t size = st[ST_SIZE];
        while (size > 0 && !SLICE_OVER(work, budget, deadline)) {
            work++;
            int64_t v = heap_pop(m.keys, m.vals, &size);
            st[ST_POPS]++;
            if (!m.alive[v])
                continue;
            int64_t before = size;
            serve(&m, v, pa, pb, &size);
            st[ST_PUSHES] += size - before;
        }
        st[ST_SIZE] = size;
        if (size == 0) { /* next partner shape */
            st[ST_SHAPE]++;
            st[ST_PHASE] = st[ST_SHAPE] >= m.nshapes ? 2 : 0;
            st[ST_NEXT] = 0;
            st[ST_POPS] = 0;
            st[ST_PUSHES] = 0;
        }
    }
    Py_END_ALLOW_THREADS
    release_all(&bs);
    return PyBool_FromLong(st[ST_PHASE] == 2);
}

/* ------------------------------------------------------------------------------------ */
/* union-find over vertically adjacent cells (legocp.graphs, legocp.retile) */

/* the root of i, halving the path on the way; one body for both index widths (uf_find:
 * int64 parents, uf_find32: int32 ones) */
#define UF_FIND(NAME, INDEX)                                      \
    static inline int64_t NAME(INDEX *parent, int64_t i)          \
    {                                                             \
        while (parent[i] != i) {                                  \
            parent[i] = parent[parent[i]];                        \
            i = parent[i];                                        \
        }                                                         \
        return i;                                                 \
    }
UF_FIND(uf_find, int64_t)
UF_FIND(uf_find32, int32_t)

/* union bricks stacked on one another; returns the number of live roots */
static int64_t
count_components_c(const int32_t *own, int64_t X, int64_t Y, int64_t Z, const uint8_t *alive,
                   int64_t n, int64_t *parent)
{
    for (int64_t i = 0; i < n; i++)
        parent[i] = i;
    /* two bricks stacked over several cells meet again in the next column: a pair just
     * joined at that height needs no second look (the unions made, in the order made,
     * and so the roots, are those of visiting every cell) */
    int32_t last[2 * 2048];
    int skip = Z <= 2048;
    for (int64_t z = 0; skip && z < Z; z++)
        last[2 * z] = last[2 * z + 1] = -1;
    int64_t cells = X * Y;
    for (int64_t c = 0; c < cells; c++) {
        const int32_t *col = own + c * Z;
        for (int64_t z = 0; z + 1 < Z; z++) {
            int32_t a = col[z], bb = col[z + 1];
            if (a >= 0 && bb >= 0) {
                if (skip) {
                    if (last[2 * z] == a && last[2 * z + 1] == bb)
                        continue;
                    last[2 * z] = a;
                    last[2 * z + 1] = bb;
                }
                int64_t ra = uf_find(parent, a), rb = uf_find(parent, bb);
                if (ra != rb)
                    parent[ra] = rb;
            }
        }
    }
    int64_t count = 0;
    for (int64_t i = 0; i < n; i++)
        if (alive[i] && parent[i] == i)
            count++;
    return count;
}

static const char owner_components_doc[] =
    "owner_components(own, shape, n, alive, labels) -> int\n\n"
    "Components of the attachment graph of n bricks from an int32 owner grid; writes a\n"
    "representative per brick to labels (int64) and returns the number of live roots.";

static PyObject *
owner_components_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z, n;
    if (!PyArg_ParseTuple(args, "y*(nnn)ny*w*", &b[0], &X, &Y, &Z, &n, &b[1], &b[2])) {
        release_all(&bs);
        return NULL;
    }
    if (!check_len(&b[0], X * Y * Z, 4, "own") || !check_len(&b[1], n, 1, "alive")
        || !check_len(&b[2], n, 8, "labels")) {
        release_all(&bs);
        return NULL;
    }
    const int32_t *own = (const int32_t *)b[0].buf;
    for (int64_t c = 0; c < (int64_t)X * Y * Z; c++)
        if (own[c] >= n) {
            PyErr_Format(PyExc_ValueError, "_kernels: owner id %d beyond %zd bricks", own[c], n);
            release_all(&bs);
            return NULL;
        }
    int64_t *parent = (int64_t *)b[2].buf;
    int64_t count = count_components_c((const int32_t *)b[0].buf, X, Y, Z,
                                       (const uint8_t *)b[1].buf, n, parent);
    for (int64_t i = 0; i < n; i++)
        parent[i] = uf_find(parent, i);
    release_all(&bs);
    return PyLong_FromLongLong(count);
}

static const char touching_other_doc[] =
    "touching_other(own, shape, labels, out)\n\n"
    "Mark in out (bool) the bricks that share an edge, in their layer, with a brick of\n"
    "another component (labels: int64 per brick).";

static PyObject *
touching_other_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z;
    if (!PyArg_ParseTuple(args, "y*(nnn)y*w*", &b[0], &X, &Y, &Z, &b[1], &b[2])) {
        release_all(&bs);
        return NULL;
    }
    int64_t n = b[2].len;
    if (!check_len(&b[0], X * Y * Z, 4, "own") || !check_len(&b[1], n, 8, "labels")) {
        release_all(&bs);
        return NULL;
    }
    const int32_t *own = (const int32_t *)b[0].buf;
    const int64_t *lab = (const int64_t *)b[1].buf;
    uint8_t *out = (uint8_t *)b[2].buf;
    for (int64_t x = 0; x < X; x++)
        for (int64_t y = 0; y < Y; y++)
            for (int64_t z = 0; z < Z; z++) {
                int32_t a = own[(x * Y + y) * Z + z];
                if (a < 0)
                    continue;
                if (a >= n) {
                    PyErr_SetString(PyExc_ValueError, "_kernels: owner id beyond labels");
                    release_all(&bs);
                    return NULL;
                }
                if (x + 1 < X) {
                    int32_t c = own[((x + 1) * Y + y) * Z + z];
                    if (c >= 0 && c < n && lab[a] != lab[c])
                        out[a] = out[c] = 1;
                }
                if (y + 1 < Y) {
                    int32_t c = own[(x * Y + y + 1) * Z + z];
                    if (c >= 0 && c < n && lab[a] != lab[c])
                        out[a] = out[c] = 1;
                }
            }
    release_all(&bs);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------ */
/* greedy re-tiling windows (legocp.retile) */

typedef struct {
    int32_t *own;
    int64_t X, Y, Z;
    int32_t *bx, *by, *bz, *bsx, *bsy;
    uint8_t *alive;
} tiles;

#define TOWN(t, x, y, z) ((t)->own[((int64_t)(x) * (t)->Y + (y)) * (t)->Z + (z)])

/* append to out the bricks stacked on or under brick i not yet stamped tag */
static int64_t
attached(tiles *t, int64_t i, int64_t *out, int64_t count, int64_t *stamp, int64_t tag)
{
    for (int dz = -1; dz <= 1; dz += 2) {
        int64_t z = t->bz[i] + dz;
        if (z < 0 || z >= t->Z)
            continue;
        for (int64_t x = t->bx[i]; x < t->bx[i] + t->bsx[i]; x++)
            for (int64_t y = t->by[i]; y < t->by[i] + t->bsy[i]; y++) {
                int32_t o = TOWN(t, x, y, z);
                if (o >= 0 && stamp[o] != tag) {
                    stamp[o] = tag;
                    out[count++] = o;
                }
            }
    }
    return count;
}

/* every target reached from start by attachments between bricks whose first cell lies in
 * box (x0, y0, z0, x1, y1, z1)? The targets (distinct) carry the mark `mark` in `marks`,
 * so the search stops as soon as the last of them is reached (the answer of searching the
 * whole box, sooner). */
static int
locally_connected(tiles *t, int64_t start, const int64_t *targets, int64_t nt,
                  const int64_t *box, int64_t *stamp, int64_t tag, int64_t *queue,
                  int64_t *marks, int64_t mark)
{
    for (int64_t k = 0; k < nt; k++)
        marks[targets[k]] = mark;
    int64_t missing = nt;
    stamp[start] = tag;
    if (marks[start] == mark)
        missing--;
    queue[0] = start;
    int64_t head = 0, tail = 1;
    while (missing > 0 && head < tail) {
        int64_t i = queue[head++];
        if (!(box[0] <= t->bx[i] && t->bx[i] < box[3] && box[1] <= t->by[i]
              && t->by[i] < box[4] && box[2] <= t->bz[i] && t->bz[i] < box[5]))
            continue; /* reached, but not explored: it lies outside the local box */
        int64_t before = tail;
        tail = attached(t, i, queue, tail, stamp, tag);
        for (int64_t k = before; k < tail; k++)
            if (marks[queue[k]] == mark)
                missing--;
    }
    return missing == 0;
}

static void
relabel(int64_t *parent, const uint8_t *alive, int64_t n, int64_t *lab)
{
    for (int64_t i = 0; i < n; i++)
        if (alive[i])
            lab[i] = uf_find(parent, i);
}

/* lowest and highest set bit of a nonzero word */
static inline int
low_bit(uint64_t w)
{
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_ctzll(w);
#else
    int k = 0;
    while (!(w & 1)) {
        w >>= 1;
        k++;
    }
    return k;
#endif
}

static inline int
high_bit(uint64_t w)
{
#if defined(__GNUC__) || defined(__clang__)
    return 63 - __builtin_clzll(w);
#else
    int k = 63;
    while (!(w >> k))
        k--;
    return k;
#endif
}

/* Re-tile layer z of a window whose freed cells there lie in [fx0, fx1) x [fy0, fy1)
 * (each side at most 64): the cells as one 64-bit word of y bits per x row, so the
 * positions where a footprint fits along a row are a few ANDs and shifts. Places exactly
 * the bricks of scanning footprint by footprint, x by x, y by y (each flipped when
 * asked): at a row, the first position (in scan order) that fits now is the one the scan
 * places next, since positions before it did not fit then and fit no better now.
 *
 * With colours (labels not NULL) a footprint fits where its cells are free and their
 * masks share a colour: one set of rows per colour c (the free cells whose mask holds c),
 * a position fits for some c. Only the colours of masks other than "any" (all ones) can
 * matter: a footprint with such a cell needs one of them, one of "any" cells only takes
 * whichever of them. When the layer's masks share a colour, every footprint of its cells
 * does: one set of rows, as without colours. labels: layer-major (layer_major). Returns
 * the new number of brick ids. */
static int64_t
retile_layer_bits(tiles *t, const int64_t *freed, int64_t nf, int64_t z, int64_t fx0,
                  int64_t fy0, int64_t fx1, int64_t fy1, const int32_t *order, int64_t nfp,
                  int flipx, int flipy, int64_t left, const uint64_t *labels, int64_t n)
{
    /* colour k's row x at rows[(k + 1) * 64 + x]; rows[x]: every free cell (without
     * colours, or where the masks share one), then the cells allowing any colour */
    uint64_t rows[65 * 64];
    int8_t slot[64]; /* the k of a colour bit, -1 none yet */
    int64_t W = fx1 - fx0, H = fy1 - fy0, Y = t->Y, nc = 0;
    uint64_t common = ~(uint64_t)0, some = 0;
    for (int64_t i = 0; i < W; i++)
        rows[i] = 0;
    if (labels != NULL)
        memset(slot, -1, sizeof slot);
    for (int64_t k = 0; k < nf; k++) {
        int64_t o = freed[k];
        if (t->bz[o] != z)
            continue;
        if (labels == NULL) {
            uint64_t bits = (((uint64_t)1 << t->bsy[o]) - 1) << (t->by[o] - fy0);
            for (int64_t x = t->bx[o]; x < t->bx[o] + t->bsx[o]; x++)
                rows[x - fx0] |= bits;
            continue;
        }
        /* one read of each mask: the rows of its colours, the "any" row, and the AND and
         * the OR (but of "any") of the layer's masks */
        for (int64_t x = t->bx[o]; x < t->bx[o] + t->bsx[o]; x++)
            for (int64_t y = t->by[o]; y < t->by[o] + t->bsy[o]; y++) {
                uint64_t m = labels[(z * t->X + x) * Y + y], bit = (uint64_t)1 << (y - fy0);
                common &= m;
                if (m == ~(uint64_t)0) {
                    rows[x - fx0] |= bit;
                    continue;
                }
                some |= m;
                for (uint64_t w = m; w; w &= w - 1) {
                    int c = low_bit(w);
                    if (slot[c] < 0) {
                        slot[c] = (int8_t)nc++;
                        for (int64_t i = 0; i < W; i++)
                            rows[nc * 64 + i] = 0;
                    }
                    rows[(slot[c] + 1) * 64 + x - fx0] |= bit;
                }
            }
    }
    uint64_t *set = rows; /* the nc sets of rows the footprints fit on */
    if (labels == NULL || common != 0) {
        /* every footprint of these cells shares a colour: all of them on one set */
        for (int64_t c = 0; c < nc; c++)
            for (int64_t i = 0; i < W; i++)
                rows[i] |= rows[(c + 1) * 64 + i];
        nc = 1;
    } else if (some == 0) {
        nc = 1; /* "any" and masks of none: the "any" cells, as one colour */
    } else {
        /* the "any" cells join every colour; a footprint of "any" cells alone takes any
         * of the colours */
        for (int64_t c = 1; c <= nc; c++)
            for (int64_t i = 0; i < W; i++)
                rows[c * 64 + i] |= rows[i];
        set = rows + 64;
    }
    for (int64_t f = 0; f < nfp && left > 0; f++) {
        int64_t sx = order[2 * f], sy = order[2 * f + 1];
        if (sx * sy > left || sx > W || sy > H)
            continue;
        uint64_t span = (((uint64_t)1 << sy) - 1);
        for (int64_t ix = 0; ix < W - sx + 1 && left > 0; ix++) {
            int64_t i = flipx ? W - sx - ix : ix;
            for (;;) {
                uint64_t fit = 0;
                for (int64_t c = 0; c < nc; c++) {
                    const uint64_t *r = set + c * 64 + i;
                    uint64_t m = r[0];
                    for (int64_t u = 1; u < sx; u++)
                        m &= r[u];
                    uint64_t fc = m;
                    for (int64_t k = 1; k < sy && fc; k++)
                        fc &= m >> k;
                    fit |= fc;
                }
                if (!fit)
                    break;
                int64_t j = flipy ? high_bit(fit) : low_bit(fit);
                int64_t x = fx0 + i, y = fy0 + j;
                for (int64_t u = 0; u < sx; u++) {
                    for (int64_t c = 0; c < nc; c++)
                        set[c * 64 + i + u] &= ~(span << j);
                    for (int64_t v = y; v < y + sy; v++)
                        TOWN(t, x + u, v, z) = (int32_t)n;
                }
                t->bx[n] = (int32_t)x; t->by[n] = (int32_t)y; t->bz[n] = (int32_t)z;
                t->bsx[n] = (int32_t)sx; t->bsy[n] = (int32_t)sy;
                t->alive[n] = 1;
                n++;
                left -= sx * sy;
            }
        }
    }
    return n;
}

/* n_windows greedy re-tiling windows on the n bricks of t (the arrays hold cap ids), seeded
 * with seed; labels: the masks layer-major (layer_major) or NULL; work: 7 * cap int64.
 * Stamps and search tags continue from tags[0] and tags[1] (updated), so what earlier runs
 * left in work never equals a tag of this one: a run on a reused buffer does what it does
 * on a zeroed one. scan: every layer cell by cell, never
 * on bit rows (the reference the tests hold the bit rows to). Returns the new number of
 * brick ids. */
static int64_t
retile_run(tiles *t, int64_t n, int64_t cap, const int8_t *pref, const int32_t *orders,
           int64_t nfp, const uint64_t *labels, int64_t n_windows, int64_t side,
           int64_t height, uint32_t seed, int64_t *stats, int64_t *work, int64_t *tags,
           int scan)
{
    int64_t X = t->X, Y = t->Y, Z = t->Z;
    int32_t *bx = t->bx, *by = t->by, *bz = t->bz, *bsx = t->bsx, *bsy = t->bsy;
    uint8_t *alive = t->alive;
    int64_t *parent = work, *stamp = work + cap, *seen = work + 2 * cap, *freed = work + 3 * cap;
    int64_t *targets = work + 4 * cap, *queue = work + 5 * cap, *lab = work + 6 * cap;
    int64_t box[6];
    uint32_t rstate[MT_N + 1];
    rng_t rng = {rstate, rstate + MT_N};
    rng_seed(rng, seed);
    int64_t seen_tag = tags[1];
    int64_t comps = count_components_c(t->own, X, Y, Z, alive, n, parent);
    relabel(parent, alive, n, lab);
    for (int64_t w = 0; w < n_windows; w++) {
        if (n + 1024 >= cap) /* out of fresh ids: the caller compacts and calls again */
            break;
        /* a random live brick, uniformly: small bricks are where bricks can be saved */
        int64_t bb = rng_randint(rng, n);
        while (!alive[bb])
            bb = rng_randint(rng, n);
        int64_t cx = bx[bb] + rng_randint(rng, bsx[bb]);
        int64_t cy = by[bb] + rng_randint(rng, bsy[bb]);
        int64_t cz = bz[bb];
        int64_t x0 = cx - side / 2 > 0 ? cx - side / 2 : 0;
        int64_t y0 = cy - side / 2 > 0 ? cy - side / 2 : 0;
        int64_t z0 = cz - height / 2 > 0 ? cz - height / 2 : 0;
        int64_t x1 = x0 + side < X ? x0 + side : X;
        int64_t y1 = y0 + side < Y ? y0 + side : Y;
        int64_t z1 = z0 + height < Z ? z0 + height : Z;
        int64_t nf = 0, tag = tags[0] + w + 1;
        for (int64_t x = x0; x < x1; x++)
            for (int64_t y = y0; y < y1; y++)
                for (int64_t z = z0; z < z1; z++) {
                    int32_t o = TOWN(t, x, y, z);
                    if (o >= 0 && stamp[o] != tag) {
                        stamp[o] = tag;
                        freed[nf++] = o;
                    }
                }
        if (nf < 2)
            continue;
        stats[0]++;
        /* the fixed bricks attached to the freed ones: the new bricks must hold them */
        seen_tag++;
        for (int64_t k = 0; k < nf; k++)
            seen[freed[k]] = seen_tag;
        int64_t nt = 0;
        for (int64_t k = 0; k < nf; k++)
            nt = attached(t, freed[k], targets, nt, seen, seen_tag);
        /* free the cells; remember the bounding box of what was freed */
        int64_t lx = X, ly = Y, lz = Z, hx = 0, hy = 0, hz = 0;
        for (int64_t k = 0; k < nf; k++) {
            int64_t o = freed[k];
            alive[o] = 0;
            for (int64_t x = bx[o]; x < bx[o] + bsx[o]; x++)
                for (int64_t y = by[o]; y < by[o] + bsy[o]; y++)
                    TOWN(t, x, y, bz[o]) = -2;
            if (bx[o] < lx) lx = bx[o];
            if (by[o] < ly) ly = by[o];
            if (bz[o] < lz) lz = bz[o];
            if (bx[o] + bsx[o] > hx) hx = bx[o] + bsx[o];
            if (by[o] + bsy[o] > hy) hy = by[o] + bsy[o];
            if (bz[o] + 1 > hz) hz = bz[o] + 1;
        }
        /* re-tile, largest bricks first, in a random scan direction */
        int flipx = rng_random(rng) < 0.5;
        int flipy = rng_random(rng) < 0.5;
        int64_t start = n;
        for (int64_t z = lz; z < hz; z++) {
            const int32_t *order = orders + (int64_t)pref[z] * nfp * 2;
            /* the layer's freed cells: how many are left and their bounding box
             * [fx0, fx1) x [fy0, fy1). A brick fits only on freed cells, so a footprint
             * larger than what is left, or a position outside the box, is skipped: the
             * same bricks at the same places as scanning every position of the window's
             * box, in the same order, in a fraction of the time */
            int64_t left = 0, fx0 = hx, fy0 = hy, fx1 = lx, fy1 = ly;
            for (int64_t k = 0; k < nf; k++) {
                int64_t o = freed[k];
                if (bz[o] != z)
                    continue;
                left += (int64_t)bsx[o] * bsy[o];
                if (bx[o] < fx0) fx0 = bx[o];
                if (by[o] < fy0) fy0 = by[o];
                if (bx[o] + bsx[o] > fx1) fx1 = bx[o] + bsx[o];
                if (by[o] + bsy[o] > fy1) fy1 = by[o] + bsy[o];
            }
            if (!scan && left > 0 && fx1 - fx0 <= 64 && fy1 - fy0 <= 64) {
                n = retile_layer_bits(t, freed, nf, z, fx0, fy0, fx1, fy1, order, nfp, flipx,
                                      flipy, left, labels, n);
                continue;
            }
            for (int64_t f = 0; f < nfp && left > 0; f++) {
                int64_t sx = order[2 * f], sy = order[2 * f + 1];
                if (sx * sy > left || sx > fx1 - fx0 || sy > fy1 - fy0)
                    continue;
                int64_t before = left;
                for (int64_t ix = 0; ix < fx1 - fx0 - sx + 1; ix++) {
                    int64_t x = flipx ? fx1 - sx - ix : fx0 + ix;
                    for (int64_t iy = 0; iy < fy1 - fy0 - sy + 1; iy++) {
                        int64_t y = flipy ? fy1 - sy - iy : fy0 + iy;
                        if (TOWN(t, x, y, z) != -2)
                            continue;
                        int fits = 1;
                        uint64_t colour = ~(uint64_t)0;
                        for (int64_t u = x; u < x + sx && fits; u++)
                            for (int64_t v = y; v < y + sy; v++) {
                                if (TOWN(t, u, v, z) != -2) {
                                    fits = 0;
                                    break;
                                }
                                if (labels != NULL) { /* a colour every cell allows */
                                    colour &= labels[(z * X + u) * Y + v];
                                    if (colour == 0) {
                                        fits = 0;
                                        break;
                                    }
                                }
                            }
                        if (fits) {
                            for (int64_t u = x; u < x + sx; u++)
                                for (int64_t v = y; v < y + sy; v++)
                                    TOWN(t, u, v, z) = (int32_t)n;
                            bx[n] = (int32_t)x; by[n] = (int32_t)y; bz[n] = (int32_t)z;
                            bsx[n] = (int32_t)sx; bsy[n] = (int32_t)sy;
                            alive[n] = 1;
                            n++;
                            left -= sx * sy;
                        }
                    }
                }
                if (left < before && left > 0) { /* shrink the box to what is left */
                    int64_t gx0 = fx1, gy0 = fy1, gx1 = fx0, gy1 = fy0;
                    for (int64_t x = fx0; x < fx1; x++)
                        for (int64_t y = fy0; y < fy1; y++)
                            if (TOWN(t, x, y, z) == -2) {
                                if (x < gx0) gx0 = x;
                                if (y < gy0) gy0 = y;
                                if (x + 1 > gx1) gx1 = x + 1;
                                if (y + 1 > gy1) gy1 = y + 1;
                            }
                    fx0 = gx0; fy0 = gy0; fx1 = gx1; fy1 = gy1;
                }
            }
        }
        int64_t placed = n - start;
        int accept = 0;
        int64_t new_comps = comps;
        /* does the window touch more than one component? only then can it join some */
        int multi = 0;
        for (int64_t k = 0; k < nf; k++)
            if (lab[freed[k]] != lab[freed[0]])
                multi = 1;
        for (int64_t k = 0; k < nt; k++)
            if (lab[targets[k]] != lab[freed[0]])
                multi = 1;
        if (!multi && placed < nf) {
            /* sufficient for keeping the components: the new bricks and every fixed brick
             * attached to a freed one meet within a margin around the window; else count */
            for (int64_t k = 0; k < placed; k++)
                targets[nt + k] = start + k;
            box[0] = lx - 8; box[1] = ly - 8; box[2] = lz - 2;
            box[3] = hx + 8; box[4] = hy + 8; box[5] = hz + 2;
            seen_tag++;
            /* stamp holds this window's tag (w + 1) on the freed bricks only: -tag marks
             * the targets */
            if (locally_connected(t, start, targets, nt + placed, box, seen, seen_tag, queue,
                                  stamp, -tag)) {
                accept = 1;
                for (int64_t k = 0; k < placed; k++)
                    lab[start + k] = lab[freed[0]];
            } else if (placed > 0) {
                /* not within the margin: search the whole layout instead of recounting its
                 * components. The window's component splits exactly when a target (a fixed
                 * brick attached to a freed one, or a new brick) is cut off from the first
                 * new brick: every other brick of it reaches a target as before, and no other
                 * component touches the freed cells. So this decides as the recount did,
                 * and the labels keep their classes */
                int64_t all[6] = {0, 0, 0, X, Y, Z};
                seen_tag++;
                accept = locally_connected(t, start, targets, nt + placed, all, seen, seen_tag,
                                           queue, stamp, -tag);
                if (accept)
                    for (int64_t k = 0; k < placed; k++)
                        lab[start + k] = lab[freed[0]];
            } else {
                new_comps = count_components_c(t->own, X, Y, Z, alive, n, parent);
                accept = new_comps <= comps;
                if (accept)
                    relabel(parent, alive, n, lab);
            }
        } else if (multi) {
            new_comps = count_components_c(t->own, X, Y, Z, alive, n, parent);
            accept = (new_comps < comps) || (new_comps == comps && placed < nf);
            if (accept)
                relabel(parent, alive, n, lab);
        }
        if (accept) {
            comps = new_comps;
            stats[1]++;
        } else { /* put the old bricks back */
            for (int64_t i = start; i < n; i++)
                alive[i] = 0;
            n = start;
            for (int64_t k = 0; k < nf; k++) {
                int64_t o = freed[k];
                alive[o] = 1;
                for (int64_t x = bx[o]; x < bx[o] + bsx[o]; x++)
                    for (int64_t y = by[o]; y < by[o] + bsy[o]; y++)
                        TOWN(t, x, y, bz[o]) = (int32_t)o;
            }
        }
    }
    tags[0] += n_windows;
    tags[1] = seen_tag;
    stats[2] = comps;
    return n;
}

/* the masks layer by layer, (z, x, y): a layer's cells along y share cache lines, where
 * the (x, y, z) grid puts each in a line of its own; NULL (no masks, or a MemoryError
 * set when *failed) */
static uint64_t *
layer_major(const uint64_t *labels, int64_t X, int64_t Y, int64_t Z, int *failed)
{
    *failed = 0;
    if (labels == NULL)
        return NULL;
    uint64_t *out = (uint64_t *)malloc((size_t)(X * Y * Z > 0 ? X * Y * Z : 1) * 8);
    if (out == NULL) {
        PyErr_NoMemory();
        *failed = 1;
        return NULL;
    }
    for (int64_t x = 0; x < X; x++)
        for (int64_t y = 0; y < Y; y++)
            for (int64_t z = 0; z < Z; z++)
                out[(z * X + x) * Y + y] = labels[(x * Y + y) * Z + z];
    return out;
}

/* parse-time checks of retile and retile_many: the buffers' sizes, labels (None or a
 * uint64 grid) into b[10]; the brick arrays' capacity in *cap */
static int
retile_buffers(Py_buffer *b, Py_ssize_t X, Py_ssize_t Y, Py_ssize_t Z, Py_ssize_t n,
               PyObject *lab_obj, const uint64_t **labels, int64_t *cap)
{
    *cap = b[1].len / 4;
    int ok = check_len(&b[0], X * Y * Z, 4, "own");
    for (int k = 1; ok && k <= 5; k++)
        ok = check_len(&b[k], *cap, 4, "brick field");
    ok = ok && check_len(&b[6], *cap, 1, "alive") && check_len(&b[7], Z, 1, "pref")
         && check_len(&b[9], 3, 8, "stats");
    if (ok && b[8].len % 8 != 0) {
        PyErr_SetString(PyExc_ValueError, "_kernels: orders must be (2, k, 2) int32");
        ok = 0;
    }
    if (ok && (n < 0 || n > *cap)) {
        PyErr_SetString(PyExc_ValueError, "_kernels: n beyond the brick arrays");
        ok = 0;
    }
    *labels = NULL;
    if (ok && lab_obj != Py_None) {
        if (PyObject_GetBuffer(lab_obj, &b[10], PyBUF_C_CONTIGUOUS) < 0)
            ok = 0;
        else if (!check_len(&b[10], X * Y * Z, 8, "labels"))
            ok = 0;
        else
            *labels = (const uint64_t *)b[10].buf;
    }
    return ok;
}

static const char retile_doc[] =
    "retile(own, shape, bx, by, bz, bsx, bsy, alive, n, pref, orders, labels, n_windows,\n"
    "       side, height, seed, stats, scan=False) -> n\n\n"
    "Run n_windows greedy re-tiling windows in place; returns the new number of brick ids.\n"
    "labels: uint64 allowed-colour masks per cell (all ones: any) or None;\n"
    "stats: int64 (windows, accepted, comps); scan: tile cell by cell, not on bit rows\n"
    "(the same bricks, slower: the reference for tests).";

/* The brick tables of retile and retile_many from their buffers b[0..6]: own, bx, by,
 * bz, bsx, bsy, alive. */
static tiles
retile_tiles(Py_buffer *b, Py_ssize_t X, Py_ssize_t Y, Py_ssize_t Z)
{
    tiles T = {(int32_t *)b[0].buf, X, Y, Z, (int32_t *)b[1].buf, (int32_t *)b[2].buf,
               (int32_t *)b[3].buf, (int32_t *)b[4].buf, (int32_t *)b[5].buf,
               (uint8_t *)b[6].buf};
    return T;
}

/* The scratch of retile and retile_many: the masks layer-major (*lz, NULL without
 * masks) and `words` zeroed int64 (at least one). 0 with a Python error set on failure,
 * nothing left allocated. */
static int
retile_scratch(const uint64_t *labels, Py_ssize_t X, Py_ssize_t Y, Py_ssize_t Z,
               int64_t words, uint64_t **lz, int64_t **work)
{
    int failed;
    *lz = layer_major(labels, X, Y, Z, &failed);
    *work = failed ? NULL : (int64_t *)calloc((size_t)(words > 0 ? words : 1), sizeof(int64_t));
    if (*work == NULL) {
        free(*lz);
        *lz = NULL;
        if (!failed)
            PyErr_NoMemory();
        return 0;
    }
    return 1;
}

static PyObject *
retile_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z, n, n_windows, side, height;
    long long seed;
    PyObject *lab_obj;
    int scan = 0;
    if (!PyArg_ParseTuple(args, "w*(nnn)w*w*w*w*w*w*ny*y*OnnnLw*|p", &b[0], &X, &Y, &Z,
                          &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &n, &b[7], &b[8], &lab_obj,
                          &n_windows, &side, &height, &seed, &b[9], &scan)) {
        release_all(&bs);
        return NULL;
    }
    const uint64_t *labels;
    int64_t cap;
    if (!retile_buffers(b, X, Y, Z, n, lab_obj, &labels, &cap)) {
        release_all(&bs);
        return NULL;
    }
    tiles T = retile_tiles(b, X, Y, Z);
    uint64_t *lz;
    int64_t *work;
    if (!retile_scratch(labels, X, Y, Z, 7 * (cap > 0 ? cap : 1), &lz, &work)) {
        release_all(&bs);
        return NULL;
    }
    int64_t tags[2] = {0, 0};
    n = retile_run(&T, n, cap, (const int8_t *)b[7].buf, (const int32_t *)b[8].buf,
                   b[8].len / 16, lz, n_windows, side, height, (uint32_t)seed,
                   (int64_t *)b[9].buf, work, tags, scan);
    free(work);
    free(lz);
    release_all(&bs);
    return PyLong_FromLongLong(n);
}

static const char retile_many_doc[] =
    "retile_many(own, shape, bx, by, bz, bsx, bsy, alive, n, pref, orders, labels,\n"
    "            n_windows, batch, side, height, seed, time_limit, stats) -> n\n\n"
    "retile in batches of `batch` windows, batch i seeded (seed * 1000003 + windows before\n"
    "it) & 0x7FFFFFFF and followed by compacting the live bricks to ids 0.. in order (own\n"
    "renumbered), until n_windows or, checked before each batch, time_limit seconds: what\n"
    "calling retile batch by batch from Python does, without returning to it (signals\n"
    "are checked between batches). Returns the number of bricks, ids 0..n-1.";

static PyObject *
retile_many_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z, n, n_windows, batch, side, height;
    long long seed;
    double time_limit;
    PyObject *lab_obj;
    if (!PyArg_ParseTuple(args, "w*(nnn)w*w*w*w*w*w*ny*y*OnnnnLdw*", &b[0], &X, &Y, &Z,
                          &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &n, &b[7], &b[8],
                          &lab_obj, &n_windows, &batch, &side, &height, &seed, &time_limit,
                          &b[9])) {
        release_all(&bs);
        return NULL;
    }
    const uint64_t *labels;
    int64_t cap;
    if (!retile_buffers(b, X, Y, Z, n, lab_obj, &labels, &cap)) {
        release_all(&bs);
        return NULL;
    }
    if (batch < 1) {
        PyErr_SetString(PyExc_ValueError, "_kernels: batch must be at least 1");
        release_all(&bs);
        return NULL;
    }
    tiles T = retile_tiles(b, X, Y, Z);
    tiles *t = &T;
    uint64_t *lz;
    int64_t *work;
    if (!retile_scratch(labels, X, Y, Z, 8 * (cap > 0 ? cap : 1), &lz, &work)) {
        release_all(&bs);
        return NULL;
    }
    int64_t *remap = work + 7 * cap, tags[2] = {0, 0};
    int64_t cells = (int64_t)X * Y * Z, done = 0;
    double t0 = monotonic_seconds();
    while (done < n_windows && monotonic_seconds() - t0 < time_limit) {
        int64_t k = batch < n_windows - done ? batch : n_windows - done;
        uint32_t s = (uint32_t)(((uint64_t)seed * 1000003u + (uint64_t)done) & 0x7FFFFFFF);
        /* without the GIL: the brick bound's thread (legocp.bounds.BackgroundBound) runs
         * its Python and numpy parts meanwhile */
        Py_BEGIN_ALLOW_THREADS
        n = retile_run(t, n, cap, (const int8_t *)b[7].buf, (const int32_t *)b[8].buf,
                       b[8].len / 16, lz, k, side, height, s, (int64_t *)b[9].buf, work,
                       tags, 0);
        /* compact, so that the id space never runs out: live bricks to 0.. in order */
        int64_t m = 0;
        for (int64_t i = 0; i < n; i++) {
            if (!t->alive[i]) {
                remap[i] = -1;
                continue;
            }
            remap[i] = m;
            t->bx[m] = t->bx[i]; t->by[m] = t->by[i]; t->bz[m] = t->bz[i];
            t->bsx[m] = t->bsx[i]; t->bsy[m] = t->bsy[i];
            m++;
        }
        memset(t->alive, 0, (size_t)cap);
        memset(t->alive, 1, (size_t)m);
        for (int64_t c = 0; c < cells; c++)
            if (t->own[c] >= 0)
                t->own[c] = (int32_t)remap[t->own[c]];
        n = m;
        done += k;
        Py_END_ALLOW_THREADS
        if (PyErr_CheckSignals() < 0) {
            free(work);
            free(lz);
            release_all(&bs);
            return NULL;
        }
    }
    free(work);
    free(lz);
    release_all(&bs);
    return PyLong_FromLongLong(n);
}

/* ------------------------------------------------------------------------------------ */
/* dual ascent of the tiling LP (legocp.bounds) */

static double
raise_cell(int64_t c, double *y, double *s, const int64_t *cell_ptr, const int64_t *cell_pl)
{
    double top = 0.0;
    for (int64_t k = cell_ptr[c]; k < cell_ptr[c + 1]; k++)
        if (s[cell_pl[k]] > top)
            top = s[cell_pl[k]];
    double slack = 1.0 - top;
    if (slack <= 1e-12)
        return 0.0;
    y[c] += slack;
    for (int64_t k = cell_ptr[c]; k < cell_ptr[c + 1]; k++)
        s[cell_pl[k]] += slack;
    return slack;
}

static const char dual_ascent_doc[] =
    "dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell, order, passes, y)\n\n"
    "A feasible solution of the tiling LP's dual written to y (float64 per cell); see\n"
    "legocp.bounds.dual_bounds.  All index arrays int64.";

static PyObject *
dual_ascent_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t passes;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*nw*", &b[0], &b[1], &b[2], &b[3], &b[4], &passes,
                          &b[5])) {
        release_all(&bs);
        return NULL;
    }
    int64_t n = b[0].len / 8 - 1, npl = b[2].len / 8 - 1;
    if (n < 0 || npl < 0 || !check_len(&b[4], n, 8, "order") || !check_len(&b[5], n, 8, "y")
        || b[1].len % 8 || b[3].len % 8) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "_kernels: bad placement arrays");
        release_all(&bs);
        return NULL;
    }
    const int64_t *cell_ptr = b[0].buf, *cell_pl = b[1].buf, *pl_ptr = b[2].buf,
                  *pl_cell = b[3].buf, *order = b[4].buf;
    double *y = b[5].buf;
    /* s per placement, then rank, stamp, nb (int64) and gain (double) per cell */
    double *s = calloc((size_t)(npl > 0 ? npl : 1), sizeof(double));
    int64_t *iw = calloc((size_t)(3 * (n > 0 ? n : 1)), sizeof(int64_t));
    double *gain = calloc((size_t)(n > 0 ? n : 1), sizeof(double));
    if (s == NULL || iw == NULL || gain == NULL) {
        free(s); free(iw); free(gain);
        release_all(&bs);
        return PyErr_NoMemory();
    }
    /* Only raw buffers from here on (held by Py_buffer, so they cannot move): let other
       threads run, so that legocp.solve can compute the bound beside the search. */
    Py_BEGIN_ALLOW_THREADS
    int64_t *rank = iw, *stamp = iw + n, *nb = iw + 2 * n;
    for (int64_t i = 0; i < n; i++)
        y[i] = 0.0;
    for (int64_t i = 0; i < n; i++)
        rank[order[i]] = i;
    for (int64_t i = 0; i < n; i++)
        raise_cell(order[i], y, s, cell_ptr, cell_pl);
    int64_t tick = 0;
    for (Py_ssize_t pass = 0; pass < passes; pass++) {
        int improved = 0;
        for (int64_t oi = 0; oi < n; oi++) {
            int64_t c = order[oi];
            double old = y[c];
            if (old <= 1e-12)
                continue;
            for (int64_t k = cell_ptr[c]; k < cell_ptr[c + 1]; k++)
                s[cell_pl[k]] -= old;
            y[c] = 0.0;
            tick++;
            stamp[c] = tick;
            int64_t m = 0;
            for (int64_t k = cell_ptr[c]; k < cell_ptr[c + 1]; k++) {
                int64_t p = cell_pl[k];
                for (int64_t q = pl_ptr[p]; q < pl_ptr[p + 1]; q++) {
                    int64_t d = pl_cell[q];
                    if (stamp[d] != tick) {
                        stamp[d] = tick;
                        nb[m++] = d;
                    }
                }
            }
            /* neighbours in order of rank (ranks are distinct: any sort gives this) */
            for (int64_t i = 1; i < m; i++) {
                int64_t v = nb[i], j = i;
                while (j > 0 && rank[nb[j - 1]] > rank[v]) {
                    nb[j] = nb[j - 1];
                    j--;
                }
                nb[j] = v;
            }
            double total = 0.0;
            for (int64_t i = 0; i < m; i++) {
                gain[i] = raise_cell(nb[i], y, s, cell_ptr, cell_pl);
                total += gain[i];
            }
            double gc = raise_cell(c, y, s, cell_ptr, cell_pl);
            total += gc;
            if (total < old - 1e-12) { /* undo */
                for (int64_t i = 0; i < m; i++) {
                    int64_t d = nb[i];
                    if (gain[i] > 0.0) {
                        y[d] -= gain[i];
                        for (int64_t k = cell_ptr[d]; k < cell_ptr[d + 1]; k++)
                            s[cell_pl[k]] -= gain[i];
                    }
                }
                double delta = old - gc;
                y[c] = old;
                for (int64_t k = cell_ptr[c]; k < cell_ptr[c + 1]; k++)
                    s[cell_pl[k]] += delta;
            } else if (total > old + 1e-9) {
                improved = 1;
            }
        }
        if (!improved)
            break;
    }
    double worst = 1.0;
    for (int64_t p = 0; p < npl; p++)
        if (s[p] > worst)
            worst = s[p];
    for (int64_t i = 0; i < n; i++)
        y[i] = y[i] / worst;
    Py_END_ALLOW_THREADS
    free(s); free(iw); free(gain);
    release_all(&bs);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------ */
/* graph work without scipy (legocp.regions, legocp.graphs, legocp.metrics, legocp.bounds):
 * the solve's labelling, components, connectivity and transposes, so that a command line
 * run imports neither scipy.ndimage nor scipy.sparse.csgraph (whose import pulls in
 * scipy.sparse.linalg and scipy.linalg) for them.  Each numbers its output exactly as the
 * scipy function it replaces: labels by first occurrence in C order. */

/* union of two roots-to-be, the smaller index the root: a component's root is then its
 * first member in scan order, which the relabelling passes rely on */
static inline void
uf_union32(int32_t *parent, int64_t a, int64_t b)
{
    int64_t ra = uf_find32(parent, a), rb = uf_find32(parent, b);
    if (ra < rb)
        parent[rb] = (int32_t)ra;
    else if (rb < ra)
        parent[ra] = (int32_t)rb;
}

static const char label_grid_doc[] =
    "label_grid(grid, shape, layer_only, labels) -> int\n\n"
    "Connected regions of a uint8 (X, Y, Z) grid, 6-connected, or with layer_only 4-connected\n"
    "within each z layer; writes 1..count (0 on empty cells) to labels (int32), numbered by\n"
    "first cell in C order, as scipy.ndimage.label numbers them; returns count.";

static PyObject *
label_grid_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z;
    int layer_only;
    if (!PyArg_ParseTuple(args, "y*(nnn)pw*", &b[0], &X, &Y, &Z, &layer_only, &b[1])) {
        release_all(&bs);
        return NULL;
    }
    int64_t cells = (int64_t)X * Y * Z;
    if (!check_len(&b[0], cells, 1, "grid") || !check_len(&b[1], cells, 4, "labels")) {
        release_all(&bs);
        return NULL;
    }
    if (cells >= INT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "_kernels: grid too large to label");
        release_all(&bs);
        return NULL;
    }
    const uint8_t *g = (const uint8_t *)b[0].buf;
    int32_t *lab = (int32_t *)b[1].buf;
    int32_t *parent = (int32_t *)malloc((size_t)(cells > 0 ? cells : 1) * sizeof(int32_t));
    if (parent == NULL) {
        release_all(&bs);
        return PyErr_NoMemory();
    }
    int64_t count = 0;
    Py_BEGIN_ALLOW_THREADS
    int64_t sx = (int64_t)Y * Z, sy = Z;
    for (int64_t x = 0; x < X; x++)
        for (int64_t y = 0; y < Y; y++)
            for (int64_t z = 0; z < Z; z++) {
                int64_t c = x * sx + y * sy + z;
                if (!g[c])
                    continue;
                parent[c] = (int32_t)c;
                if (x > 0 && g[c - sx])
                    uf_union32(parent, c, c - sx);
                if (y > 0 && g[c - sy])
                    uf_union32(parent, c, c - sy);
                if (!layer_only && z > 0 && g[c - 1])
                    uf_union32(parent, c, c - 1);
            }
    for (int64_t c = 0; c < cells; c++) {
        if (!g[c]) {
            lab[c] = 0;
            continue;
        }
        int64_t r = uf_find32(parent, c);
        lab[c] = r == c ? (int32_t)++count : lab[r];  /* the root comes first */
    }
    Py_END_ALLOW_THREADS
    free(parent);
    release_all(&bs);
    return PyLong_FromLongLong(count);
}

static const char pair_components_doc[] =
    "pair_components(a, b, n, labels) -> int\n\n"
    "Connected components of the undirected graph on n nodes with edges a[k]-b[k] (int64);\n"
    "writes 0..count-1 per node to labels (int64), numbered by smallest node, as\n"
    "scipy.sparse.csgraph.connected_components(directed=False) numbers them.";

static PyObject *
pair_components_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*y*nw*", &b[0], &b[1], &n, &b[2])) {
        release_all(&bs);
        return NULL;
    }
    Py_ssize_t m = b[0].len / 8;
    if (!check_len(&b[0], m, 8, "a") || !check_len(&b[1], m, 8, "b")
        || !check_len(&b[2], n, 8, "labels") || n >= INT32_MAX) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "_kernels: too many nodes");
        release_all(&bs);
        return NULL;
    }
    const int64_t *ea = (const int64_t *)b[0].buf, *eb = (const int64_t *)b[1].buf;
    for (Py_ssize_t k = 0; k < m; k++)
        if (ea[k] < 0 || ea[k] >= n || eb[k] < 0 || eb[k] >= n) {
            PyErr_Format(PyExc_ValueError, "_kernels: edge %zd beyond %zd nodes", k, n);
            release_all(&bs);
            return NULL;
        }
    int64_t *lab = (int64_t *)b[2].buf;
    int32_t *parent = (int32_t *)malloc((size_t)(n > 0 ? n : 1) * sizeof(int32_t));
    if (parent == NULL) {
        release_all(&bs);
        return PyErr_NoMemory();
    }
    int64_t count = 0;
    for (int64_t i = 0; i < n; i++)
        parent[i] = (int32_t)i;
    for (Py_ssize_t k = 0; k < m; k++)
        uf_union32(parent, ea[k], eb[k]);
    for (int64_t i = 0; i < n; i++) {
        int64_t r = uf_find32(parent, i);
        lab[i] = r == i ? count++ : lab[r];
    }
    free(parent);
    release_all(&bs);
    return PyLong_FromLongLong(count);
}

static const char node_connectivity_doc[] =
    "node_connectivity(pairs, n, sources, sinks, out)\n\n"
    "Internally node-disjoint paths between sources[k] and sinks[k] (int64, distinct) in the\n"
    "undirected graph on n nodes with the edges pairs ((m, 2) int64): the maximum flow of\n"
    "the node-split network (legocp.metrics.split_graph) by shortest augmenting paths;\n"
    "writes each count to out (int64).";

static PyObject *
node_connectivity_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*ny*y*w*", &b[0], &n, &b[1], &b[2], &b[3])) {
        release_all(&bs);
        return NULL;
    }
    Py_ssize_t m = b[0].len / 16, k = b[1].len / 8;
    if (!check_len(&b[0], m, 16, "pairs") || !check_len(&b[1], k, 8, "sources")
        || !check_len(&b[2], k, 8, "sinks") || !check_len(&b[3], k, 8, "out")) {
        release_all(&bs);
        return NULL;
    }
    const int64_t *pr = (const int64_t *)b[0].buf;
    const int64_t *src = (const int64_t *)b[1].buf, *snk = (const int64_t *)b[2].buf;
    for (Py_ssize_t e = 0; e < 2 * m; e++)
        if (pr[e] < 0 || pr[e] >= n) {
            PyErr_Format(PyExc_ValueError, "_kernels: pair node %lld beyond %zd nodes",
                         (long long)pr[e], n);
            release_all(&bs);
            return NULL;
        }
    for (Py_ssize_t q = 0; q < k; q++)
        if (src[q] < 0 || src[q] >= n || snk[q] < 0 || snk[q] >= n || src[q] == snk[q]) {
            PyErr_SetString(PyExc_ValueError, "_kernels: a source or sink out of range");
            release_all(&bs);
            return NULL;
        }
    int64_t V = 2 * (int64_t)n, E = 2 * ((int64_t)n + 2 * (int64_t)m);
    int64_t *head = (int64_t *)malloc((size_t)(V + 1) * sizeof(int64_t));
    int64_t *nxt = (int64_t *)malloc((size_t)(E + 1) * sizeof(int64_t));
    int64_t *to = (int64_t *)malloc((size_t)(E + 1) * sizeof(int64_t));
    int64_t *pred = (int64_t *)malloc((size_t)(V + 1) * sizeof(int64_t));
    int64_t *queue = (int64_t *)malloc((size_t)(V + 1) * sizeof(int64_t));
    int64_t *seen = (int64_t *)malloc((size_t)(V + 1) * sizeof(int64_t));
    uint8_t *cap = (uint8_t *)malloc((size_t)(E + 1));
    if (!head || !nxt || !to || !pred || !queue || !seen || !cap) {
        free(head); free(nxt); free(to); free(pred); free(queue); free(seen); free(cap);
        release_all(&bs);
        return PyErr_NoMemory();
    }
    int64_t *out = (int64_t *)b[3].buf;
    Py_BEGIN_ALLOW_THREADS
    for (int64_t v = 0; v < V; v++) {
        head[v] = -1;
        seen[v] = -1;
    }
    int64_t ne = 0;
    /* arc e (capacity 1) and its residual e ^ 1 (capacity 0) */
#define ADD_ARC(u, v) do { \
        to[ne] = (v); nxt[ne] = head[u]; head[u] = ne; ne++; \
        to[ne] = (u); nxt[ne] = head[v]; head[v] = ne; ne++; } while (0)
    for (int64_t i = 0; i < n; i++)
        ADD_ARC(2 * i, 2 * i + 1);  /* in -> out */
    for (Py_ssize_t e = 0; e < m; e++) {
        int64_t u = pr[2 * e], v = pr[2 * e + 1];
        ADD_ARC(2 * u + 1, 2 * v);
        ADD_ARC(2 * v + 1, 2 * u);
    }
#undef ADD_ARC
    int64_t stamp = 0;
    for (Py_ssize_t q = 0; q < k; q++) {
        for (int64_t e = 0; e < E; e++)
            cap[e] = !(e & 1);
        int64_t S = 2 * src[q] + 1, T = 2 * snk[q], flow = 0;
        for (;;) {
            stamp++;
            int64_t qh = 0, qt = 0;
            queue[qt++] = S;
            seen[S] = stamp;
            while (qh < qt && seen[T] != stamp) {
                int64_t u = queue[qh++];
                for (int64_t e = head[u]; e >= 0; e = nxt[e]) {
                    int64_t v = to[e];
                    if (cap[e] && seen[v] != stamp) {
                        seen[v] = stamp;
                        pred[v] = e;
                        queue[qt++] = v;
                    }
                }
            }
            if (seen[T] != stamp)
                break;
            for (int64_t v = T; v != S; v = to[pred[v] ^ 1]) {
                cap[pred[v]] -= 1;
                cap[pred[v] ^ 1] += 1;
            }
            flow++;
        }
        out[q] = flow;
    }
    Py_END_ALLOW_THREADS
    free(head); free(nxt); free(to); free(pred); free(queue); free(seen); free(cap);
    release_all(&bs);
    Py_RETURN_NONE;
}

static const char csr_transpose_doc[] =
    "csr_transpose(ptr, idx, n, out_ptr, out_idx)\n\n"
    "The transpose of a 0/1 sparse pattern in CSR form (ptr: rows + 1, idx: column per\n"
    "entry, int64) with n columns: out_ptr (n + 1) and out_idx (the rows of each column,\n"
    "increasing), by a counting sort in O(rows + n + entries), as scipy's tocsc.";

static PyObject *
csr_transpose_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*y*nw*w*", &b[0], &b[1], &n, &b[2], &b[3])) {
        release_all(&bs);
        return NULL;
    }
    Py_ssize_t rows = b[0].len / 8 - 1, nnz = b[1].len / 8;
    if (rows < 0 || !check_len(&b[0], rows + 1, 8, "ptr") || !check_len(&b[2], n + 1, 8, "out_ptr")
        || !check_len(&b[3], nnz, 8, "out_idx")) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "_kernels: ptr is empty");
        release_all(&bs);
        return NULL;
    }
    const int64_t *ptr = (const int64_t *)b[0].buf, *idx = (const int64_t *)b[1].buf;
    if (ptr[0] != 0 || ptr[rows] != nnz) {
        PyErr_SetString(PyExc_ValueError, "_kernels: ptr does not span idx");
        release_all(&bs);
        return NULL;
    }
    for (Py_ssize_t r = 0; r < rows; r++)
        if (ptr[r + 1] < ptr[r]) {
            PyErr_SetString(PyExc_ValueError, "_kernels: ptr decreases");
            release_all(&bs);
            return NULL;
        }
    for (Py_ssize_t e = 0; e < nnz; e++)
        if (idx[e] < 0 || idx[e] >= n) {
            PyErr_Format(PyExc_ValueError, "_kernels: column %lld beyond %zd",
                         (long long)idx[e], n);
            release_all(&bs);
            return NULL;
        }
    int64_t *optr = (int64_t *)b[2].buf, *oidx = (int64_t *)b[3].buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t c = 0; c <= n; c++)
        optr[c] = 0;
    for (Py_ssize_t e = 0; e < nnz; e++)
        optr[idx[e] + 1]++;
    for (Py_ssize_t c = 0; c < n; c++)
        optr[c + 1] += optr[c];
    /* fill with optr[c] as each column's cursor, then shift the cursors back */
    for (Py_ssize_t r = 0; r < rows; r++)
        for (int64_t e = ptr[r]; e < ptr[r + 1]; e++)
            oidx[optr[idx[e]]++] = r;
    for (Py_ssize_t c = n; c > 0; c--)
        optr[c] = optr[c - 1];
    optr[0] = 0;
    Py_END_ALLOW_THREADS
    release_all(&bs);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------------------ */

/* ------------------------------------------------------------------------------------ */
/* owner grid of brick rows (legocp.layout.owner_grid) */

static const char paint_owner_doc[] =
    "paint_owner(own, shape, rows) -> bool\n\n"
    "Write into own (int32, the grid's shape, already -1) the row index of every brick of\n"
    "rows ((n, 5) int64: x, y, z, sx, sy), later rows winning where rows overlap. False,\n"
    "own untouched, when a size is not positive or a cell leaves the grid.";

static PyObject *
paint_owner_k(PyObject *self, PyObject *args)
{
    bufset bs;
    memset(&bs, 0, sizeof bs);
    Py_buffer *b = bs.b;
    Py_ssize_t X, Y, Z;
    if (!PyArg_ParseTuple(args, "w*(nnn)y*", &b[0], &X, &Y, &Z, &b[1])) {
        release_all(&bs);
        return NULL;
    }
    if (!check_len(&b[0], X * Y * Z, 4, "own") || b[1].len % 40 != 0) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "_kernels: rows must be (n, 5) int64");
        release_all(&bs);
        return NULL;
    }
    int32_t *own = (int32_t *)b[0].buf;
    const int64_t *r = (const int64_t *)b[1].buf;
    int64_t n = b[1].len / 40;
    for (int64_t i = 0; i < n; i++) {
        const int64_t *q = r + 5 * i;
        if (q[3] <= 0 || q[4] <= 0 || q[0] < 0 || q[1] < 0 || q[2] < 0 || q[2] >= Z
            || q[0] + q[3] > X || q[1] + q[4] > Y) {
            release_all(&bs);
            Py_RETURN_FALSE;
        }
    }
    for (int64_t i = 0; i < n; i++) {
        const int64_t *q = r + 5 * i;
        for (int64_t x = q[0]; x < q[0] + q[3]; x++)
            for (int64_t y = q[1]; y < q[1] + q[4]; y++)
                own[(x * Y + y) * Z + q[2]] = (int32_t)i;
    }
    release_all(&bs);
    Py_RETURN_TRUE;
}

static PyMethodDef methods[] = {
    {"merge_step", merge_step, METH_VARARGS, merge_step_doc},
    {"owner_components", owner_components_k, METH_VARARGS, owner_components_doc},
    {"touching_other", touching_other_k, METH_VARARGS, touching_other_doc},
    {"retile", retile_k, METH_VARARGS, retile_doc},
    {"retile_many", retile_many_k, METH_VARARGS, retile_many_doc},
    {"paint_owner", paint_owner_k, METH_VARARGS, paint_owner_doc},
    {"dual_ascent", dual_ascent_k, METH_VARARGS, dual_ascent_doc},
    {"label_grid", label_grid_k, METH_VARARGS, label_grid_doc},
    {"pair_components", pair_components_k, METH_VARARGS, pair_components_doc},
    {"node_connectivity", node_connectivity_k, METH_VARARGS, node_connectivity_doc},
    {"csr_transpose", csr_transpose_k, METH_VARARGS, csr_transpose_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT, "legocp._kernels",
    "Compiled loops of legocp (merge, greedy windows, union-find, dual ascent, labelling,\n"
    "connectivity); see the Python wrappers in legocp.warm.merge, legocp.retile,\n"
    "legocp.graphs, legocp.regions, legocp.metrics, legocp.bounds.",
    -1, methods,
};

PyMODINIT_FUNC
PyInit__kernels(void)
{
    return PyModule_Create(&moduledef);
}
