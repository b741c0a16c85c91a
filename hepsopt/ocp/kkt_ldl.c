/*
 * A sparse LDL^T factorisation of IPOPT's KKT systems behind the MA27 calling sequence
 * (hepsopt's own code; it is not HSL's MA27 and shares none of its algorithm).
 *
 * IPOPT loads the routines ma27id, ma27ad, ma27bd and ma27cd from the library its option `hsllib`
 * names; this file implements that calling sequence: at the first factorisation of a structure (IPOPT
 * analyses once per solve) a minimum-degree order, then, at every factorisation, the elimination tree
 * and an up-looking sparse LDL^T with 1x1 pivots in that order. IPOPT's augmented system lists the
 * primal nodes (the variables, then the slacks) before the dual ones (the equality rows, then the
 * inequality rows), whose diagonal is zero while IPOPT does not regularise them: a dual node may go
 * only once a primal neighbour it is coupled to has gone that no other dual node took (a greedy
 * matching), so the eliminated rows keep full rank in the eliminated columns and its pivot,
 * -sum a^2 / d, is not zero; a primal node with a zero diagonal waits for a coupled neighbour too. A
 * pivot that is exactly zero reports the matrix singular (INFO(1) = 3), which IPOPT answers by
 * regularising. The inertia is the number of negative pivots (INFO(15)), as IPOPT expects.
 *
 * Every array the factor needs lives in the arrays IPOPT passes (the order and the node flags in IKEEP,
 * the pattern of L and the order in IW, L's values and the pivots in A): no global state, so several
 * IPOPT instances, in any order or thread, each own their factor. IPOPT's indices are 1-based.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef int fint;

#define MAGIC 0x4c444c31 /* "LDL1" */
#define HEAD 4           /* IW: magic, n, nnz(L), unused */
/* IKEEP[2n + i]: the node's flags; IKEEP[2n] also holds whether the structure is ordered */
#define FLAG_DUAL 1
#define FLAG_ORDERED 2

/* IKEEP (3n): [0, n) the pivot order (position -> node), [n, 2n) its inverse, [2n, 3n) the flags */

/* A binary heap of (degree, node) with lazy deletion: an entry is stale once the node's degree changed. */
typedef struct {
    fint *deg, *node, size, cap;
} heap_t;

static int heap_less(const heap_t *h, fint a, fint b) {
    return h->deg[a] < h->deg[b] || (h->deg[a] == h->deg[b] && h->node[a] < h->node[b]);
}

static void heap_swap(heap_t *h, fint a, fint b) {
    fint d = h->deg[a], v = h->node[a];
    h->deg[a] = h->deg[b];
    h->node[a] = h->node[b];
    h->deg[b] = d;
    h->node[b] = v;
}

static void heap_push(heap_t *h, fint degree, fint node) {
    if (h->size == h->cap) {
        h->cap = 2 * h->cap + 16;
        h->deg = realloc(h->deg, (size_t)h->cap * sizeof(fint));
        h->node = realloc(h->node, (size_t)h->cap * sizeof(fint));
    }
    fint i = h->size++;
    h->deg[i] = degree;
    h->node[i] = node;
    while (i > 0 && heap_less(h, i, (i - 1) / 2)) {
        heap_swap(h, i, (i - 1) / 2);
        i = (i - 1) / 2;
    }
}

static void heap_pop(heap_t *h) {
    fint i = 0;
    h->size--;
    h->deg[0] = h->deg[h->size];
    h->node[0] = h->node[h->size];
    for (;;) {
        fint l = 2 * i + 1, r = l + 1, m = i;
        if (l < h->size && heap_less(h, l, m)) m = l;
        if (r < h->size && heap_less(h, r, m)) m = r;
        if (m == i) break;
        heap_swap(h, i, m);
        i = m;
    }
}

static void order_min_degree(fint n, fint nz, const fint *irn, const fint *icn, const double *a, fint *perm,
                             fint *iperm, fint *flags) {
    /* the symmetric pattern as adjacency lists (the elimination graph, which gains the fill) and the
       original edges with their |a_ij| (for which node may go when) */
    fint *deg = calloc((size_t)n, sizeof(fint));
    fint *cap = malloc((size_t)n * sizeof(fint));
    fint **adj = malloc((size_t)n * sizeof(fint *));
    fint *optr = calloc((size_t)n + 1, sizeof(fint));
    fint *oadj = malloc((size_t)(2 * nz + 1) * sizeof(fint));
    double *owgt = malloc((size_t)(2 * nz + 1) * sizeof(double));
    fint *mark = calloc((size_t)n, sizeof(fint));
    fint *match = malloc((size_t)n * sizeof(fint)); /* a primal node: the dual row that took it, or -1 */
    char *dual = calloc((size_t)n, 1);
    char *small = malloc((size_t)n);
    char *eliminated = calloc((size_t)n, 1);
    double *diag = calloc((size_t)n, sizeof(double));
    double *coupling = calloc((size_t)n, sizeof(double));
    fint e, i, j, k, stamp = 0;
    for (e = 0; e < nz; e++) {
        i = irn[e] - 1;
        j = icn[e] - 1;
        if (i == j) {
            diag[i] += a[e];
        } else {
            optr[i + 1]++;
            optr[j + 1]++;
            coupling[i] = fmax(coupling[i], fabs(a[e]));
            coupling[j] = fmax(coupling[j], fabs(a[e]));
        }
    }
    for (i = 0; i < n; i++) optr[i + 1] += optr[i];
    {
        fint *next = malloc((size_t)n * sizeof(fint));
        memcpy(next, optr, (size_t)n * sizeof(fint));
        for (e = 0; e < nz; e++) {
            i = irn[e] - 1;
            j = icn[e] - 1;
            if (i == j) continue;
            oadj[next[i]] = j;
            owgt[next[i]++] = fabs(a[e]);
            oadj[next[j]] = i;
            owgt[next[j]++] = fabs(a[e]);
        }
        free(next);
    }
    for (i = 0; i < n; i++) {
        small[i] = (char)(diag[i] == 0.0);
        match[i] = -1;
    }
    /* IPOPT's augmented system lists the primal nodes (x, then the slacks) before the dual ones (the
       equality rows, then the inequality rows): the dual nodes are the longest tail of nodes with a zero
       diagonal and no edge among them */
    for (i = n - 1; i >= 0; i--) {
        if (!small[i]) break;
        fint p, ok = 1;
        for (p = optr[i]; p < optr[i + 1]; p++)
            if (oadj[p] > i && dual[oadj[p]]) ok = 0;
        if (!ok) break;
        dual[i] = 1;
    }
    for (i = 0; i < n; i++) flags[i] = dual[i] ? FLAG_DUAL : 0;
    /* the elimination graph, without duplicate edges */
    for (i = 0; i < n; i++) {
        fint m = 0;
        stamp++;
        deg[i] = optr[i + 1] - optr[i];
        cap[i] = deg[i] + 4;
        adj[i] = malloc((size_t)cap[i] * sizeof(fint));
        for (fint p = optr[i]; p < optr[i + 1]; p++) {
            j = oadj[p];
            if (mark[j] != stamp) {
                mark[j] = stamp;
                adj[i][m++] = j;
            }
        }
        deg[i] = m;
    }
    heap_t heap = {NULL, NULL, 0, 0};
    for (i = 0; i < n; i++)
        if (!small[i]) heap_push(&heap, deg[i], i);
    for (k = 0; k < n; k++) {
        /* the node of least degree among those that may go: a node with a nonzero diagonal; a primal one
           with a zero diagonal once a neighbour it is coupled to has gone; a dual one once a primal
           neighbour it is coupled to has gone that no other dual row took (its pivot is then
           -sum a^2 / d, not zero: the eliminated rows keep a full rank in the eliminated columns) */
        fint best = -1, partner = -1;
        while (heap.size > 0) {
            fint d0 = heap.deg[0], v0 = heap.node[0];
            heap_pop(&heap);
            if (eliminated[v0] || deg[v0] != d0) continue;
            if (small[v0] && !dual[v0]) {
                fint any = 0;
                for (fint p = optr[v0]; p < optr[v0 + 1]; p++)
                    if (eliminated[oadj[p]] && owgt[p] > 1e-12 * coupling[v0]) any = 1;
                if (!any) continue;
            }
            if (dual[v0]) {
                double strongest = 0.0;
                partner = -1;
                for (fint p = optr[v0]; p < optr[v0 + 1]; p++) {
                    j = oadj[p];
                    if (eliminated[j] && !dual[j] && match[j] < 0 && owgt[p] > 1e-12 * coupling[v0] &&
                        owgt[p] > strongest) {
                        strongest = owgt[p];
                        partner = j;
                    }
                }
                if (partner < 0) continue; /* pushed again when another neighbour goes */
            }
            best = v0;
            break;
        }
        if (best < 0) { /* nothing may go: the least degree goes anyway (IPOPT regularises if it is zero) */
            for (i = 0; i < n; i++) {
                if (eliminated[i]) continue;
                if (best < 0 || deg[i] < deg[best]) best = i;
            }
            partner = -1;
        }
        fint v = best;
        if (partner >= 0) match[partner] = v;
        perm[k] = v;
        iperm[v] = k;
        eliminated[v] = 1;
        /* its neighbours become a clique: each keeps its live neighbours but v and gains v's others */
        for (fint p = 0; p < deg[v]; p++) {
            fint u = adj[v][p], m = 0, extra = 0;
            stamp++;
            for (fint q = 0; q < deg[u]; q++) {
                fint w = adj[u][q];
                if (!eliminated[w]) {
                    adj[u][m++] = w;
                    mark[w] = stamp;
                }
            }
            deg[u] = m;
            mark[u] = stamp;
            for (fint q = 0; q < deg[v]; q++) extra += mark[adj[v][q]] != stamp;
            if (deg[u] + extra > cap[u]) {
                cap[u] = 2 * (deg[u] + extra);
                adj[u] = realloc(adj[u], (size_t)cap[u] * sizeof(fint));
            }
            for (fint q = 0; q < deg[v]; q++) {
                fint w = adj[v][q];
                if (mark[w] != stamp) {
                    adj[u][deg[u]++] = w;
                    mark[w] = stamp;
                }
            }
            heap_push(&heap, deg[u], u); /* it may go now, or later: checked when popped */
        }
    }
    free(heap.deg);
    free(heap.node);
    for (i = 0; i < n; i++) free(adj[i]);
    free(adj);
    free(deg);
    free(cap);
    free(optr);
    free(oadj);
    free(owgt);
    free(mark);
    free(match);
    free(dual);
    free(small);
    free(eliminated);
    free(diag);
    free(coupling);
}

/* The upper triangle of P A P^T in compressed columns (duplicates kept: the factorisation sums them). */
static void permuted_upper(fint n, fint nz, const fint *irn, const fint *icn, const double *a, const fint *iperm,
                           fint *cp, fint *ci, double *cx) {
    fint e, k;
    for (k = 0; k <= n; k++) cp[k] = 0;
    for (e = 0; e < nz; e++) {
        fint i = iperm[irn[e] - 1], j = iperm[icn[e] - 1];
        cp[(i > j ? i : j) + 1]++;
    }
    for (k = 0; k < n; k++) cp[k + 1] += cp[k];
    fint *next = malloc((size_t)n * sizeof(fint));
    memcpy(next, cp, (size_t)n * sizeof(fint));
    for (e = 0; e < nz; e++) {
        fint i = iperm[irn[e] - 1], j = iperm[icn[e] - 1];
        fint col = i > j ? i : j, row = i > j ? j : i;
        fint q = next[col]++;
        ci[q] = row;
        cx[q] = a[e];
    }
    free(next);
}

/* The elimination tree and the column counts of L. */
static fint symbolic(fint n, const fint *cp, const fint *ci, fint *parent, fint *lnz, fint *flag) {
    fint k, p, i, total = 0;
    for (k = 0; k < n; k++) {
        parent[k] = -1;
        flag[k] = k;
        lnz[k] = 0;
        for (p = cp[k]; p < cp[k + 1]; p++) {
            for (i = ci[p]; i < k && flag[i] != k; i = parent[i]) {
                if (parent[i] == -1) parent[i] = k;
                lnz[i]++;
                flag[i] = k;
            }
        }
    }
    for (k = 0; k < n; k++) total += lnz[k];
    return total;
}

/* Up-looking LDL^T: returns the first position whose pivot is (numerically) zero, or -1. */
static fint numeric(fint n, const fint *cp, const fint *ci, const double *cx, const fint *parent, const fint *lp,
                    fint *lnz, fint *li, double *lx, double *d, fint *flag, fint *pattern, double *y, double tiny) {
    fint k, p, i, top, len;
    for (k = 0; k < n; k++) {
        y[k] = 0.0;
        lnz[k] = 0;
        flag[k] = -1;
    }
    for (k = 0; k < n; k++) {
        top = n;
        flag[k] = k;
        for (p = cp[k]; p < cp[k + 1]; p++) {
            i = ci[p];
            y[i] += cx[p];
            for (len = 0; flag[i] != k; i = parent[i]) {
                pattern[len++] = i;
                flag[i] = k;
            }
            while (len > 0) pattern[--top] = pattern[--len];
        }
        double dk = y[k];
        y[k] = 0.0;
        for (; top < n; top++) {
            i = pattern[top];
            double yi = y[i];
            y[i] = 0.0;
            fint end = lp[i] + lnz[i];
            for (p = lp[i]; p < end; p++) y[li[p]] -= lx[p] * yi;
            double l = yi / d[i];
            dk -= l * yi;
            li[end] = k;
            lx[end] = l;
            lnz[i]++;
        }
        if (!(fabs(dk) > tiny)) {
            for (fint q = 0; q < n; q++) y[q] = 0.0;
            return k;
        }
        d[k] = dk;
    }
    return -1;
}

void ma27id_(fint *icntl, double *cntl) {
    memset(icntl, 0, 30 * sizeof(fint));
    memset(cntl, 0, 5 * sizeof(double));
    cntl[0] = 0.1;
}

void ma27ad_(const fint *N, const fint *NZ, const fint *irn, const fint *icn, fint *iw, const fint *liw, fint *ikeep,
             fint *iw1, fint *nsteps, const fint *iflag, const fint *icntl, const double *cntl, fint *info,
             double *ops) {
    (void)iw;
    (void)liw;
    (void)iw1;
    (void)iflag;
    (void)icntl;
    (void)cntl;
    fint n = *N, nz = *NZ, e;
    memset(info, 0, 20 * sizeof(fint));
    for (e = 0; e < nz; e++) {
        if (irn[e] < 1 || irn[e] > n || icn[e] < 1 || icn[e] > n) {
            info[0] = 1;
            info[1] = e + 1;
            return;
        }
    }
    /* the order waits for the first values (a zero diagonal must wait for a neighbour) */
    memset(ikeep, 0, (size_t)(3 * n) * sizeof(fint));
    /* the factor's size is known only once ordered: ask for a generous bound (IPOPT multiplies it by 5
       and grows it when ma27bd reports more) */
    info[4] = 4 * nz + 2 * n + 16;
    info[5] = 4 * nz + 4 * n + HEAD + 16;
    *nsteps = 1;
    *ops = 0.0;
}

void ma27bd_(const fint *N, const fint *NZ, const fint *irn, const fint *icn, double *a, const fint *la, fint *iw,
             const fint *liw, fint *ikeep, const fint *nsteps, fint *maxfrt, fint *iw1, const fint *icntl,
             const double *cntl, fint *info) {
    (void)nsteps;
    (void)iw1;
    (void)icntl;
    (void)cntl;
    fint n = *N, nz = *NZ, k;
    fint *perm = ikeep, *iperm = ikeep + n;
    memset(info, 0, 20 * sizeof(fint));
    fint *cp = malloc((size_t)(n + 1) * sizeof(fint));
    fint *ci = malloc((size_t)(nz > 0 ? nz : 1) * sizeof(fint));
    double *cx = malloc((size_t)(nz > 0 ? nz : 1) * sizeof(double));
    fint *parent = malloc((size_t)n * sizeof(fint));
    fint *lnz = malloc((size_t)n * sizeof(fint));
    fint *flag = malloc((size_t)n * sizeof(fint));
    fint *pattern = malloc((size_t)n * sizeof(fint));
    double *y = malloc((size_t)n * sizeof(double));
    const double tiny = 1e-300; /* a pivot is zero only when it is (IPOPT regularises then) */
    do {
        if (!(ikeep[2 * n] & FLAG_ORDERED)) {
            /* the first factorisation of this structure (IPOPT analyses once per solve) orders it */
            order_min_degree(n, nz, irn, icn, a, perm, iperm, ikeep + 2 * n);
            ikeep[2 * n] |= FLAG_ORDERED;
        }
        permuted_upper(n, nz, irn, icn, a, iperm, cp, ci, cx);
        fint nnzl = symbolic(n, cp, ci, parent, lnz, flag);
        fint need_la = nnzl + n, need_liw = HEAD + (n + 1) + nnzl + n;
        if (need_liw > *liw) {
            info[0] = -3;
            info[1] = need_liw;
            break;
        }
        if (need_la > *la) {
            info[0] = -4;
            info[1] = need_la;
            break;
        }
        /* the input values are in cx now: A and IW take the factor */
        fint *lp = iw + HEAD, *li = lp + n + 1, *pw = li + nnzl;
        double *lx = a, *d = a + nnzl;
        lp[0] = 0;
        for (k = 0; k < n; k++) lp[k + 1] = lp[k] + lnz[k];
        fint zero = numeric(n, cp, ci, cx, parent, lp, lnz, li, lx, d, flag, pattern, y, tiny);
        if (zero >= 0) {
            /* a zero pivot: singular in this order; IPOPT regularises and calls again */
            info[0] = 3;
            info[1] = zero; /* the rank found before the zero pivot */
            iw[0] = 0;
            break;
        }
        fint neg = 0;
        for (k = 0; k < n; k++) neg += d[k] < 0.0;
        iw[0] = MAGIC;
        iw[1] = n;
        iw[2] = nnzl;
        memcpy(pw, perm, (size_t)n * sizeof(fint));
        info[8] = need_la;
        info[9] = need_liw;
        info[14] = neg;
        *maxfrt = n > 0 ? n : 1;
    } while (0);
    free(cp);
    free(ci);
    free(cx);
    free(parent);
    free(lnz);
    free(flag);
    free(pattern);
    free(y);
}

void ma27cd_(const fint *N, const double *a, const fint *la, const fint *iw, const fint *liw, double *w,
             const fint *maxfrt, double *rhs, fint *iw1, const fint *nsteps, const fint *icntl, const double *cntl) {
    (void)la;
    (void)liw;
    (void)iw1;
    (void)nsteps;
    (void)icntl;
    (void)cntl;
    fint n = *N, j, p;
    if (iw[0] != MAGIC || iw[1] != n || *maxfrt < n) return;
    fint nnzl = iw[2];
    const fint *lp = iw + HEAD, *li = lp + n + 1, *perm = li + nnzl;
    const double *lx = a, *d = a + nnzl;
    double *x = w;
    for (j = 0; j < n; j++) x[j] = rhs[perm[j]];
    for (j = 0; j < n; j++) {
        double xj = x[j];
        for (p = lp[j]; p < lp[j + 1]; p++) x[li[p]] -= lx[p] * xj;
    }
    for (j = 0; j < n; j++) x[j] /= d[j];
    for (j = n - 1; j >= 0; j--) {
        double xj = x[j];
        for (p = lp[j]; p < lp[j + 1]; p++) xj -= lx[p] * x[li[p]];
        x[j] = xj;
    }
    for (j = 0; j < n; j++) rhs[perm[j]] = x[j];
}

/* the names IPOPT may look the routines up by */
void ma27id(fint *icntl, double *cntl) { ma27id_(icntl, cntl); }
void ma27ad(const fint *N, const fint *NZ, const fint *irn, const fint *icn, fint *iw, const fint *liw, fint *ikeep,
            fint *iw1, fint *nsteps, const fint *iflag, const fint *icntl, const double *cntl, fint *info,
            double *ops) {
    ma27ad_(N, NZ, irn, icn, iw, liw, ikeep, iw1, nsteps, iflag, icntl, cntl, info, ops);
}
void ma27bd(const fint *N, const fint *NZ, const fint *irn, const fint *icn, double *a, const fint *la, fint *iw,
            const fint *liw, fint *ikeep, const fint *nsteps, fint *maxfrt, fint *iw1, const fint *icntl,
            const double *cntl, fint *info) {
    ma27bd_(N, NZ, irn, icn, a, la, iw, liw, ikeep, nsteps, maxfrt, iw1, icntl, cntl, info);
}
void ma27cd(const fint *N, const double *a, const fint *la, const fint *iw, const fint *liw, double *w,
            const fint *maxfrt, double *rhs, fint *iw1, const fint *nsteps, const fint *icntl, const double *cntl) {
    ma27cd_(N, a, la, iw, liw, w, maxfrt, rhs, iw1, nsteps, icntl, cntl);
}
