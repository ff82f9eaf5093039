/* bench_svg.c: a small SVG line/scatter plot writer for the bench report (bench.h): no plotting
 * tool is needed to see the figures, and the numbers behind every point are in report.md. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "bench/bench.h"

/* About this many tick intervals per linear axis; the step is 1, 2 or 5 times a power of ten. */
#define BENCH_SVG_TICKS 4
#define BENCH_SVG_MAX_TICKS 12
#define BENCH_SVG_DOT 3.5
/* Text metrics of the 12-unit sans-serif font, for the legend's width and the label boxes. */
#define BENCH_SVG_CHAR_W 6.8
#define BENCH_SVG_LABEL_CHAR_W 5.6 /* 10-unit point labels */
#define BENCH_SVG_LABEL_H 11.0
#define BENCH_SVG_MAX_LABELS (BENCH_SERIES_MAX * BENCH_POINTS_MAX)

/* One colour per series, in order (bench_plots.c gives every render mode the same series index in
 * every plot, so a mode keeps its colour across plots). */
static const char *const bench_svg_colour[BENCH_SERIES_MAX] = {
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
    "#7f7f7f", "#bcbd22", "#393b79", "#ad494a"};

typedef struct bench_svg_buf {
    char *p;
    size_t len, cap;
    int fail;
} bench_svg_buf;

static void bench_svg_put(bench_svg_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void bench_svg_put(bench_svg_buf *b, const char *fmt, ...)
{
    if (b->fail) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        const size_t room = b->p ? b->cap - b->len : 0;
        const int n = vsnprintf(b->p ? b->p + b->len : NULL, room, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->fail = 1;
            return;
        }
        if ((size_t)n < room) {
            b->len += (size_t)n;
            return;
        }
        if (ldir_grow((void **)&b->p, &b->cap, b->len + (size_t)n + 1, 1, 4096)) {
            b->fail = 1;
            return;
        }
    }
}

static void bench_svg_text(bench_svg_buf *b, const char *s)
{
    for (; *s; s++) switch (*s) {
        case '&': bench_svg_put(b, "&amp;"); break;
        case '<': bench_svg_put(b, "&lt;"); break;
        case '>': bench_svg_put(b, "&gt;"); break;
        case '"': bench_svg_put(b, "&quot;"); break;
        default:
            if ((unsigned char)*s >= 0x20) bench_svg_put(b, "%c", *s);
        }
}

void bench_plot_add(bench_plot *p, int k, const char *name, double x, double y, const char *label)
{
    if (k < 0 || k >= BENCH_SERIES_MAX) return;
    while (p->nseries <= k) {
        memset(&p->s[p->nseries], 0, sizeof p->s[0]);
        p->s[p->nseries].lines = 1;
        p->nseries++;
    }
    bench_series *s = &p->s[k];
    if (name && !s->name[0]) snprintf(s->name, sizeof s->name, "%s", name);
    if (s->n >= BENCH_POINTS_MAX) return;
    s->x[s->n] = x;
    s->y[s->n] = y;
    snprintf(s->label[s->n], sizeof s->label[0], "%s", label ? label : "");
    s->n++;
}

static int bench_svg_usable(double v, int logaxis)
{
    return isfinite(v) && (!logaxis || v > 0);
}

/* An axis: data range -> [lo, hi] in transformed units (log10 for a log axis), and its ticks
 * (data values, round numbers inside [lo, hi]). */
typedef struct bench_axis {
    int log;
    double lo, hi;
    int nticks;
    double tick[BENCH_SVG_MAX_TICKS];
} bench_axis;

static double bench_svg_tf(const bench_axis *a, double v)
{
    return a->log ? log10(v) : v;
}

/* 1, 2 or 5 times a power of ten, the smallest at least x (> 0). */
static double bench_svg_nice(double x)
{
    const double p = pow(10, floor(log10(x))), f = x / p;
    return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * p;
}

/* The 1-2-5 value after v (a 1-2-5 value): 1 -> 2 -> 5 -> 10. */
static double bench_svg_next125(double v)
{
    const double p = pow(10, floor(log10(v) + 1e-9)), m = v / p;
    return (m < 1.5 ? 2 : m < 3.5 ? 5 : 10) * p;
}

/* The axis spans the data out to the round ticks around it: a range of non-negative data never
 * reaches below 0, and every tick is a round number. A log axis spans whole decades (1, 2, 5
 * between them when it spans fewer than three). */
static void bench_svg_range(bench_axis *a, double mn, double mx)
{
    if (!(mn <= mx)) { /* no usable point: any range */
        mn = a->log ? 1 : 0;
        mx = a->log ? 10 : 1;
    }
    a->nticks = 0;
    if (a->log) {
        /* from the 1-2-5 value at or below the least datum to the one at or above the greatest */
        double lo = pow(10, floor(log10(mn))), hi = pow(10, floor(log10(mx)));
        while (bench_svg_next125(lo) <= mn) lo = bench_svg_next125(lo);
        while (hi < mx) hi = bench_svg_next125(hi);
        if (hi <= lo) hi = lo * 10;
        a->lo = log10(lo);
        a->hi = log10(hi);
        /* ticks: the 1-2-5 values inside, only the powers of ten (and the ends) when too many */
        double v[3 * 40];
        int nv = 0;
        for (double d = floor(log10(lo)) - 1; d <= ceil(log10(hi)) && nv < 3 * 40 - 3; d++)
            for (int m = 0; m < 3; m++) {
                const double t = (m == 0 ? 1 : m == 1 ? 2 : 5) * pow(10, d);
                if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) v[nv++] = t;
            }
        const int thin = nv > BENCH_SVG_MAX_TICKS / 2 + 1;
        for (int i = 0; i < nv && a->nticks < BENCH_SVG_MAX_TICKS; i++) {
            const double mant = v[i] / pow(10, floor(log10(v[i]) + 1e-9));
            if (!thin || i == 0 || i == nv - 1 || fabs(mant - 1) < 1e-6) a->tick[a->nticks++] = v[i];
        }
        return;
    }
    double span = mx - mn;
    if (!(span > 1e-12 * (fabs(mn) + fabs(mx)))) span = mn != 0 ? fabs(mn) : 1.0;
    const double step = bench_svg_nice(span / BENCH_SVG_TICKS);
    double lo = floor(mn / step) * step, hi = ceil(mx / step) * step;
    if (hi - lo < step) hi = lo + step;
    if (mn == mx) { /* one value: a tick below and above */
        lo = mn - step;
        hi = mx + step;
        if (mn >= 0 && lo < 0) lo = 0;
    }
    a->lo = lo;
    a->hi = hi;
    for (double t = lo; t <= hi + 0.5 * step && a->nticks < BENCH_SVG_MAX_TICKS; t += step)
        a->tick[a->nticks++] = fabs(t) < 1e-9 * step ? 0.0 : t;
}

/* A tick label: round numbers print short (%g), big ones as 50k / 2M. */
static void bench_svg_tick_text(char *buf, size_t n, double v)
{
    const double a = fabs(v);
    if (a >= 1e6 && a < 1e12) snprintf(buf, n, "%gM", v / 1e6);
    else if (a >= 1e4 && a < 1e6) snprintf(buf, n, "%gk", v / 1e3);
    else snprintf(buf, n, "%g", v);
}

/* Point labels that would overlap one already placed (or leave the plot area) are left out;
 * the point keeps its tooltip and report.md its number. */
typedef struct bench_svg_box {
    double x0, y0, x1, y1;
} bench_svg_box;

static int bench_svg_place(bench_svg_box *placed, int *n, bench_svg_box b, double xmax, double ymin)
{
    if (b.x1 > xmax || b.y0 < ymin) return 0;
    for (int i = 0; i < *n; i++)
        if (b.x0 < placed[i].x1 && placed[i].x0 < b.x1 && b.y0 < placed[i].y1 && placed[i].y0 < b.y1) return 0;
    if (*n < BENCH_SVG_MAX_LABELS) placed[(*n)++] = b;
    return 1;
}

/* The plot area in canvas units and its two axes: data to canvas. */
typedef struct bench_svg_frame {
    bench_axis ax, ay;
    double x0, x1, y0, y1;
} bench_svg_frame;

static double bench_svg_px(const bench_svg_frame *g, double v)
{
    return g->x0 + (bench_svg_tf(&g->ax, v) - g->ax.lo) / (g->ax.hi - g->ax.lo) * (g->x1 - g->x0);
}

static double bench_svg_py(const bench_svg_frame *g, double v)
{
    return g->y1 - (bench_svg_tf(&g->ay, v) - g->ay.lo) / (g->ay.hi - g->ay.lo) * (g->y1 - g->y0);
}

/* Round ticks, labelled with the data value, and the two axis labels. */
static void bench_svg_axes(bench_svg_buf *b, const bench_svg_frame *g, const bench_plot *p)
{
    const double x0 = g->x0, x1 = g->x1, y0 = g->y0, y1 = g->y1;
    for (int k = 0; k < 2; k++) {
        const bench_axis *a = k ? &g->ay : &g->ax;
        for (int t = 0; t < a->nticks; t++) {
            const double f = (bench_svg_tf(a, a->tick[t]) - a->lo) / (a->hi - a->lo);
            char lab[32];
            bench_svg_tick_text(lab, sizeof lab, a->tick[t]);
            if (!k) {
                const double px = x0 + f * (x1 - x0);
                bench_svg_put(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
                              px, y0, px, y1);
                bench_svg_put(b, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n", px,
                              y1 + 16, lab);
            } else {
                const double py = y1 - f * (y1 - y0);
                bench_svg_put(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
                              x0, py, x1, py);
                bench_svg_put(b, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n", x0 - 5,
                              py + 4, lab);
            }
        }
    }
    bench_svg_put(b, "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">", 0.5 * (x0 + x1),
                  BENCH_SVG_H - 12);
    bench_svg_text(b, p->xlabel);
    bench_svg_put(b, "%s</text>\n", g->ax.log ? " (log)" : "");
    bench_svg_put(b, "<text x=\"16\" y=\"%.1f\" text-anchor=\"middle\" transform=\"rotate(-90 16 %.1f)\">",
                  0.5 * (y0 + y1), 0.5 * (y0 + y1));
    bench_svg_text(b, p->ylabel);
    bench_svg_put(b, "%s</text>\n", g->ay.log ? " (log)" : "");
}

/* Series k: its line (if joined), its dots with their labels where they find room (placed: the
 * labels drawn so far), its legend entry. */
static void bench_svg_series(bench_svg_buf *b, const bench_svg_frame *g, const bench_series *s, int k,
                             bench_svg_box *placed, int *nplaced)
{
    const char *col = bench_svg_colour[k % BENCH_SERIES_MAX];
    const int lx = g->ax.log, ly_log = g->ay.log;
    int drawn = 0;
    if (s->lines) {
        for (int i = 0; i < s->n; i++) {
            if (!bench_svg_usable(s->x[i], lx) || !bench_svg_usable(s->y[i], ly_log)) continue;
            if (!drawn) bench_svg_put(b, "<polyline fill=\"none\" stroke=\"%s\" points=\"", col);
            bench_svg_put(b, "%s%.2f,%.2f", drawn ? " " : "", bench_svg_px(g, s->x[i]), bench_svg_py(g, s->y[i]));
            drawn++;
        }
        if (drawn) bench_svg_put(b, "\"/>\n");
    }
    for (int i = 0; i < s->n; i++) {
        if (!bench_svg_usable(s->x[i], lx) || !bench_svg_usable(s->y[i], ly_log)) continue;
        const double px = bench_svg_px(g, s->x[i]), py = bench_svg_py(g, s->y[i]);
        bench_svg_put(b, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.1f\" fill=\"%s\"><title>", px, py,
                      BENCH_SVG_DOT, col);
        bench_svg_text(b, s->name);
        bench_svg_put(b, " %s: %.4g, %.4g</title></circle>\n", s->label[i], s->x[i], s->y[i]);
        /* above right of the dot, else above left; else left out */
        const double lw = BENCH_SVG_LABEL_CHAR_W * (double)strlen(s->label[i]);
        const bench_svg_box right = {px + 5, py - 5 - BENCH_SVG_LABEL_H, px + 5 + lw, py - 5};
        const bench_svg_box left = {px - 5 - lw, py - 5 - BENCH_SVG_LABEL_H, px - 5, py - 5};
        int at = 0;
        if (s->label[i][0]) {
            if (bench_svg_place(placed, nplaced, right, g->x1, g->y0)) at = 1;
            else if (left.x0 >= g->x0 && bench_svg_place(placed, nplaced, left, g->x1, g->y0)) at = 2;
        }
        if (at) {
            bench_svg_put(b, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"10\" fill=\"%s\">",
                          at == 1 ? right.x0 : left.x0, py - 5, col);
            bench_svg_text(b, s->label[i]);
            bench_svg_put(b, "</text>\n");
        }
    }
    /* legend to the right of the plot area */
    const double ly = g->y0 + 8 + 18.0 * k;
    bench_svg_put(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"10\" height=\"10\" fill=\"%s\"/>", g->x1 + 12,
                  ly - 9, col);
    bench_svg_put(b, "<text x=\"%.1f\" y=\"%.1f\">", g->x1 + 27, ly);
    bench_svg_text(b, s->name);
    bench_svg_put(b, "</text>\n");
}

int bench_svg(const bench_plot *p, char **text, size_t *len, ldir_err *e)
{
    bench_svg_frame g = {.ax = {.log = p->logx}, .ay = {.log = p->logy}};
    double xmn = INFINITY, xmx = -INFINITY, ymn = INFINITY, ymx = -INFINITY;
    for (int k = 0; k < p->nseries; k++)
        for (int i = 0; i < p->s[k].n; i++) {
            const double x = p->s[k].x[i], y = p->s[k].y[i];
            if (!bench_svg_usable(x, g.ax.log) || !bench_svg_usable(y, g.ay.log)) continue;
            xmn = fmin(xmn, x);
            xmx = fmax(xmx, x);
            ymn = fmin(ymn, y);
            ymx = fmax(ymx, y);
        }
    bench_svg_range(&g.ax, xmn, xmx);
    bench_svg_range(&g.ay, ymn, ymx);
    g.x0 = BENCH_SVG_LEFT;
    g.x1 = BENCH_SVG_W - BENCH_SVG_RIGHT;
    g.y0 = BENCH_SVG_TOP;
    g.y1 = BENCH_SVG_H - BENCH_SVG_BOTTOM;
    /* the canvas grows to the right until the longest legend entry fits */
    size_t longest = 0;
    for (int k = 0; k < p->nseries; k++)
        if (strlen(p->s[k].name) > longest) longest = strlen(p->s[k].name);
    const int cw = (int)ceil(fmax(BENCH_SVG_W, g.x1 + 27 + BENCH_SVG_CHAR_W * (double)longest + 8));
    bench_svg_box placed[BENCH_SVG_MAX_LABELS];
    int nplaced = 0;
    bench_svg_buf b = {0};
    bench_svg_put(&b,
                  "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
                  "viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" font-size=\"12\">\n",
                  cw, BENCH_SVG_H, cw, BENCH_SVG_H);
    bench_svg_put(&b, "<rect x=\"0\" y=\"0\" width=\"%d\" height=\"%d\" fill=\"white\"/>\n",
                  cw, BENCH_SVG_H);
    bench_svg_put(&b, "<text x=\"%d\" y=\"22\" font-size=\"15\">", BENCH_SVG_LEFT);
    bench_svg_text(&b, p->title);
    bench_svg_put(&b, "</text>\n");
    bench_svg_put(&b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                      "stroke=\"#444\"/>\n", g.x0, g.y0, g.x1 - g.x0, g.y1 - g.y0);
    bench_svg_axes(&b, &g, p);
    for (int k = 0; k < p->nseries; k++) bench_svg_series(&b, &g, &p->s[k], k, placed, &nplaced);
    bench_svg_put(&b, "</svg>\n");
    if (b.fail) {
        ldir_free(b.p);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a plot");
    }
    *text = b.p;
    *len = b.len;
    return 0;
}

int bench_svg_write(const char *path, const bench_plot *p, ldir_err *e)
{
    char *t;
    size_t n;
    int rc = bench_svg(p, &t, &n, e);
    if (rc) return rc;
    if (!(rc = fs_mkdirs_for(path, e))) rc = fs_write_atomic(path, t, n, e);
    ldir_free(t);
    return rc;
}
