/* bench_sheet.c: the contact sheet of the bench report: one frame in every mode beside the
 * truth, each over its hole map, every column labelled (bench.h). Composed in memory and written
 * with image.h; the labels are drawn with a built-in 5x7 bitmap font, so no font library. */
#include <math.h>
#include <string.h>

#include "bench/bench.h"
#include "eval/metrics.h"

static const char *const bench_sheet_rgb[] = {"R", "G", "B"};

/* The classic 5x7 LCD font, printable ASCII 0x20..0x7E: five columns per glyph, left to right;
 * bit r of a column is row r from the top (bit 7 unused). Lower-case descenders are squeezed into
 * the 7 rows. */
#define BENCH_FONT_FIRST 0x20
#define BENCH_FONT_LAST 0x7E
static const unsigned char bench_font[BENCH_FONT_LAST - BENCH_FONT_FIRST + 1][BENCH_FONT_W] = {
    {0x00, 0x00, 0x00, 0x00, 0x00}, /* ' ' */
    {0x00, 0x00, 0x5F, 0x00, 0x00}, /* '!' */
    {0x00, 0x07, 0x00, 0x07, 0x00}, /* '"' */
    {0x14, 0x7F, 0x14, 0x7F, 0x14}, /* '#' */
    {0x24, 0x2A, 0x7F, 0x2A, 0x12}, /* '$' */
    {0x23, 0x13, 0x08, 0x64, 0x62}, /* '%' */
    {0x36, 0x49, 0x55, 0x22, 0x50}, /* '&' */
    {0x00, 0x05, 0x03, 0x00, 0x00}, /* ''' */
    {0x00, 0x1C, 0x22, 0x41, 0x00}, /* '(' */
    {0x00, 0x41, 0x22, 0x1C, 0x00}, /* ')' */
    {0x08, 0x2A, 0x1C, 0x2A, 0x08}, /* * */
    {0x08, 0x08, 0x3E, 0x08, 0x08}, /* '+' */
    {0x00, 0x50, 0x30, 0x00, 0x00}, /* ',' */
    {0x08, 0x08, 0x08, 0x08, 0x08}, /* '-' */
    {0x00, 0x60, 0x60, 0x00, 0x00}, /* '.' */
    {0x20, 0x10, 0x08, 0x04, 0x02}, /* / */
    {0x3E, 0x51, 0x49, 0x45, 0x3E}, /* '0' */
    {0x00, 0x42, 0x7F, 0x40, 0x00}, /* '1' */
    {0x42, 0x61, 0x51, 0x49, 0x46}, /* '2' */
    {0x21, 0x41, 0x45, 0x4B, 0x31}, /* '3' */
    {0x18, 0x14, 0x12, 0x7F, 0x10}, /* '4' */
    {0x27, 0x45, 0x45, 0x45, 0x39}, /* '5' */
    {0x3C, 0x4A, 0x49, 0x49, 0x30}, /* '6' */
    {0x01, 0x71, 0x09, 0x05, 0x03}, /* '7' */
    {0x36, 0x49, 0x49, 0x49, 0x36}, /* '8' */
    {0x06, 0x49, 0x49, 0x29, 0x1E}, /* '9' */
    {0x00, 0x36, 0x36, 0x00, 0x00}, /* ':' */
    {0x00, 0x56, 0x36, 0x00, 0x00}, /* ';' */
    {0x00, 0x08, 0x14, 0x22, 0x41}, /* '<' */
    {0x14, 0x14, 0x14, 0x14, 0x14}, /* '=' */
    {0x41, 0x22, 0x14, 0x08, 0x00}, /* '>' */
    {0x02, 0x01, 0x51, 0x09, 0x06}, /* '?' */
    {0x32, 0x49, 0x79, 0x41, 0x3E}, /* '@' */
    {0x7E, 0x11, 0x11, 0x11, 0x7E}, /* 'A' */
    {0x7F, 0x49, 0x49, 0x49, 0x36}, /* 'B' */
    {0x3E, 0x41, 0x41, 0x41, 0x22}, /* 'C' */
    {0x7F, 0x41, 0x41, 0x22, 0x1C}, /* 'D' */
    {0x7F, 0x49, 0x49, 0x49, 0x41}, /* 'E' */
    {0x7F, 0x09, 0x09, 0x01, 0x01}, /* 'F' */
    {0x3E, 0x41, 0x41, 0x51, 0x32}, /* 'G' */
    {0x7F, 0x08, 0x08, 0x08, 0x7F}, /* 'H' */
    {0x00, 0x41, 0x7F, 0x41, 0x00}, /* 'I' */
    {0x20, 0x40, 0x41, 0x3F, 0x01}, /* 'J' */
    {0x7F, 0x08, 0x14, 0x22, 0x41}, /* 'K' */
    {0x7F, 0x40, 0x40, 0x40, 0x40}, /* 'L' */
    {0x7F, 0x02, 0x04, 0x02, 0x7F}, /* 'M' */
    {0x7F, 0x04, 0x08, 0x10, 0x7F}, /* 'N' */
    {0x3E, 0x41, 0x41, 0x41, 0x3E}, /* 'O' */
    {0x7F, 0x09, 0x09, 0x09, 0x06}, /* 'P' */
    {0x3E, 0x41, 0x51, 0x21, 0x5E}, /* 'Q' */
    {0x7F, 0x09, 0x19, 0x29, 0x46}, /* 'R' */
    {0x46, 0x49, 0x49, 0x49, 0x31}, /* 'S' */
    {0x01, 0x01, 0x7F, 0x01, 0x01}, /* 'T' */
    {0x3F, 0x40, 0x40, 0x40, 0x3F}, /* 'U' */
    {0x1F, 0x20, 0x40, 0x20, 0x1F}, /* 'V' */
    {0x7F, 0x20, 0x18, 0x20, 0x7F}, /* 'W' */
    {0x63, 0x14, 0x08, 0x14, 0x63}, /* 'X' */
    {0x03, 0x04, 0x78, 0x04, 0x03}, /* 'Y' */
    {0x61, 0x51, 0x49, 0x45, 0x43}, /* 'Z' */
    {0x00, 0x00, 0x7F, 0x41, 0x41}, /* '[' */
    {0x02, 0x04, 0x08, 0x10, 0x20}, /* backslash */
    {0x41, 0x41, 0x7F, 0x00, 0x00}, /* ']' */
    {0x04, 0x02, 0x01, 0x02, 0x04}, /* '^' */
    {0x40, 0x40, 0x40, 0x40, 0x40}, /* '_' */
    {0x00, 0x01, 0x02, 0x04, 0x00}, /* '`' */
    {0x20, 0x54, 0x54, 0x54, 0x78}, /* 'a' */
    {0x7F, 0x48, 0x44, 0x44, 0x38}, /* 'b' */
    {0x38, 0x44, 0x44, 0x44, 0x20}, /* 'c' */
    {0x38, 0x44, 0x44, 0x48, 0x7F}, /* 'd' */
    {0x38, 0x54, 0x54, 0x54, 0x18}, /* 'e' */
    {0x08, 0x7E, 0x09, 0x01, 0x02}, /* 'f' */
    {0x08, 0x14, 0x54, 0x54, 0x3C}, /* 'g' */
    {0x7F, 0x08, 0x04, 0x04, 0x78}, /* 'h' */
    {0x00, 0x44, 0x7D, 0x40, 0x00}, /* 'i' */
    {0x20, 0x40, 0x44, 0x3D, 0x00}, /* 'j' */
    {0x00, 0x7F, 0x10, 0x28, 0x44}, /* 'k' */
    {0x00, 0x41, 0x7F, 0x40, 0x00}, /* 'l' */
    {0x7C, 0x04, 0x18, 0x04, 0x78}, /* 'm' */
    {0x7C, 0x08, 0x04, 0x04, 0x78}, /* 'n' */
    {0x38, 0x44, 0x44, 0x44, 0x38}, /* 'o' */
    {0x7C, 0x14, 0x14, 0x14, 0x08}, /* 'p' */
    {0x08, 0x14, 0x14, 0x18, 0x7C}, /* 'q' */
    {0x7C, 0x08, 0x04, 0x04, 0x08}, /* 'r' */
    {0x48, 0x54, 0x54, 0x54, 0x20}, /* 's' */
    {0x04, 0x3F, 0x44, 0x40, 0x20}, /* 't' */
    {0x3C, 0x40, 0x40, 0x20, 0x7C}, /* 'u' */
    {0x1C, 0x20, 0x40, 0x20, 0x1C}, /* 'v' */
    {0x3C, 0x40, 0x30, 0x40, 0x3C}, /* 'w' */
    {0x44, 0x28, 0x10, 0x28, 0x44}, /* 'x' */
    {0x0C, 0x50, 0x50, 0x50, 0x3C}, /* 'y' */
    {0x44, 0x64, 0x54, 0x4C, 0x44}, /* 'z' */
    {0x00, 0x08, 0x36, 0x41, 0x00}, /* '{' */
    {0x00, 0x00, 0x7F, 0x00, 0x00}, /* '|' */
    {0x00, 0x41, 0x36, 0x08, 0x00}, /* '}' */
    {0x08, 0x04, 0x08, 0x10, 0x08}, /* '~' */
};

int bench_glyph_bit(int ch, int col, int row)
{
    if (col < 0 || col >= BENCH_FONT_W || row < 0 || row >= BENCH_FONT_H) return 0;
    if (ch < BENCH_FONT_FIRST || ch > BENCH_FONT_LAST) ch = '?';
    return (bench_font[ch - BENCH_FONT_FIRST][col] >> row) & 1;
}

int bench_text_width(const char *text, int scale)
{
    int n = 0, best = 0;
    for (const char *p = text; *p; p++) {
        if (*p == '\n') n = 0;
        else if (++n > best) best = n;
    }
    return best ? (best * BENCH_FONT_ADV - 1) * scale : 0;
}

int bench_text_lines(const char *text)
{
    if (!*text) return 0;
    int n = 1;
    for (const char *p = text; *p; p++) n += *p == '\n' && p[1];
    return n;
}

void bench_text(img *im, int x, int y, int scale, const char *text, const float rgb[3])
{
    LDIR_ASSERT(im->nch >= 3 && scale >= 1);
    int cx = x, cy = y;
    for (const unsigned char *p = (const unsigned char *)text; *p; p++) {
        if (*p == '\n') {
            cx = x;
            cy += BENCH_FONT_LINE * scale;
            continue;
        }
        /* bytes outside the font (UTF-8, control characters) draw as '?' rather than nothing, so a
         * label never silently loses a character */
        const int ch = *p >= BENCH_FONT_FIRST && *p <= BENCH_FONT_LAST ? *p : '?';
        for (int col = 0; col < BENCH_FONT_W; col++)
            for (int row = 0; row < BENCH_FONT_H; row++) {
                if (!bench_glyph_bit(ch, col, row)) continue;
                for (int sy = 0; sy < scale; sy++)
                    for (int sx = 0; sx < scale; sx++) {
                        const int px = cx + col * scale + sx, py = cy + row * scale + sy;
                        if (px < 0 || py < 0 || px >= im->w || py >= im->h) continue; /* clipped */
                        float *d = im->px + ((size_t)py * (size_t)im->w + (size_t)px) * (size_t)im->nch;
                        d[0] = rgb[0];
                        d[1] = rgb[1];
                        d[2] = rgb[2];
                    }
            }
        cx += BENCH_FONT_ADV * scale;
    }
}

int bench_holemap(const img *render, const img *truth, img *out, ldir_err *e)
{
    const int ra = img_channel(render, "A"), ta = img_channel(truth, "A");
    const int rz = img_channel(render, "Z"), tz = img_channel(truth, "Z");
    if (ra < 0 || ta < 0) return err_set(e, LDIR_EFORMAT, NULL, 0, "hole map: no channel A");
    if (render->w != truth->w || render->h != truth->h)
        return err_set(e, LDIR_ERANGE, NULL, 0, "hole map: %dx%d against a %dx%d truth", render->w,
                       render->h, truth->w, truth->h);
    if (img_alloc(out, truth->w, truth->h, 3, bench_sheet_rgb, e)) return e->code;
    const size_t n = (size_t)truth->w * (size_t)truth->h;
    for (size_t p = 0; p < n; p++) {
        const float *r = render->px + p * (size_t)render->nch, *t = truth->px + p * (size_t)truth->nch;
        const int rc = r[ra] > EVAL_COVER_THRESH, tc = t[ta] > EVAL_COVER_THRESH;
        float c[3] = {0, 0, 0};
        if (tc && !rc) {
            c[0] = 1; /* hole: red */
        } else if (!tc && rc) {
            c[1] = 0.4f; /* extra: blue */
            c[2] = 1;
        } else if (tc && rc) {
            /* the same rule as metrics.h's wrong_surface */
            const int wrong = rz >= 0 && tz >= 0 &&
                              !(fabsf(r[rz] - t[tz]) <= (float)EVAL_WRONG_SURFACE_REL * t[tz]);
            c[0] = c[1] = wrong ? 1.0f : 0.6f;
            c[2] = wrong ? 0.0f : 0.6f;
        }
        memcpy(out->px + 3 * p, c, sizeof c);
    }
    return 0;
}

/* The largest text scale (at most BENCH_SHEET_TEXT_SCALE) at which every label fits its column. */
static int bench_sheet_scale(const char *const *labels, int n, int w)
{
    int scale = BENCH_SHEET_TEXT_SCALE;
    for (int k = 0; labels && k < n; k++)
        while (scale > 1 && labels[k] && bench_text_width(labels[k], scale) > w - 2 * BENCH_SHEET_PAD)
            scale--;
    return scale;
}

int bench_sheet_label_h(const char *const *labels, int n, int w)
{
    int lines = 0;
    for (int k = 0; labels && k < n; k++)
        if (labels[k] && bench_text_lines(labels[k]) > lines) lines = bench_text_lines(labels[k]);
    if (!lines) return 0;
    const int scale = bench_sheet_scale(labels, n, w);
    return lines * BENCH_FONT_LINE * scale + 2 * BENCH_SHEET_PAD;
}

int bench_sheet(const img *const *frames, const char *const *labels, int n, img *out, ldir_err *e)
{
    if (n < 1) return err_set(e, LDIR_EUSAGE, NULL, 0, "contact sheet: no frames");
    const int w = frames[0]->w, h = frames[0]->h;
    for (int k = 0; k < n; k++) {
        if (frames[k]->w != w || frames[k]->h != h)
            return err_set(e, LDIR_ERANGE, NULL, 0, "contact sheet: frame %d is %dx%d, not %dx%d", k,
                           frames[k]->w, frames[k]->h, w, h);
        for (int c = 0; c < 3; c++)
            if (img_channel(frames[k], bench_sheet_rgb[c]) < 0)
                return err_set(e, LDIR_EFORMAT, NULL, 0, "contact sheet: frame %d has no %s", k,
                               bench_sheet_rgb[c]);
        if (img_channel(frames[k], "A") < 0)
            return err_set(e, LDIR_EFORMAT, NULL, 0, "contact sheet: frame %d has no A", k);
    }
    const int g = BENCH_SHEET_GAP, lh = bench_sheet_label_h(labels, n, w);
    const int top = g + lh; /* first row of the frames */
    const int W = n * w + (n + 1) * g, H = lh + 2 * h + 3 * g;
    if (img_alloc(out, W, H, 3, bench_sheet_rgb, e)) return e->code;
    for (size_t p = 0; p < (size_t)W * H * 3; p++) out->px[p] = BENCH_SHEET_BG;
    const float ink[3] = {BENCH_SHEET_INK, BENCH_SHEET_INK, BENCH_SHEET_INK};
    const int scale = bench_sheet_scale(labels, n, w);
    int rc = 0;
    for (int k = 0; k < n && !rc; k++) {
        img hm = {0};
        if ((rc = bench_holemap(frames[k], frames[0], &hm, e))) break;
        const int ch[3] = {img_channel(frames[k], "R"), img_channel(frames[k], "G"),
                           img_channel(frames[k], "B")};
        const int ox = g + k * (w + g);
        for (int j = 0; j < h; j++)
            for (int i = 0; i < w; i++) {
                const float *s = frames[k]->px + ((size_t)j * w + i) * (size_t)frames[k]->nch;
                float *d = out->px + ((size_t)(top + j) * W + ox + i) * 3;
                float *dh = out->px + ((size_t)(top + g + h + j) * W + ox + i) * 3;
                for (int c = 0; c < 3; c++) {
                    const float v = s[ch[c]];
                    d[c] = v < 0 ? 0 : v > 1 ? 1 : v;
                    dh[c] = hm.px[((size_t)j * w + i) * 3 + c];
                }
            }
        img_free(&hm);
        /* the label, centred over its column; a line too long for the column is clipped there,
         * not drawn over the neighbour's */
        if (labels && labels[k] && lh) {
            img col = {0};
            if ((rc = img_alloc(&col, w, lh, 3, bench_sheet_rgb, e))) break;
            for (size_t p = 0; p < (size_t)w * lh * 3; p++) col.px[p] = BENCH_SHEET_BG;
            const int tw = bench_text_width(labels[k], scale);
            bench_text(&col, tw < w ? (w - tw) / 2 : BENCH_SHEET_PAD, BENCH_SHEET_PAD, scale, labels[k], ink);
            for (int j = 0; j < lh; j++)
                memcpy(out->px + ((size_t)(g + j) * W + ox) * 3, col.px + (size_t)j * w * 3,
                       (size_t)w * 3 * sizeof(float));
            img_free(&col);
        }
    }
    if (rc) img_free(out);
    return rc;
}
