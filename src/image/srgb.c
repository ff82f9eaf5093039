/* srgb.c: the sRGB transfer function (IEC 61966-2-1) and alpha association for PNG frames
 * (image.h). PNG holds display-referred, straight-alpha codes; ldir's images are linear with
 * colour associated with A, as in EXR. */
#include <math.h>

#include "image/image.h"

/* The piecewise curve of IEC 61966-2-1: linear below the knee, a 2.4 power above. */
#define SRGB_KNEE_LINEAR 0.0031308
#define SRGB_KNEE_CODE 0.04045
#define SRGB_SLOPE 12.92
#define SRGB_A 0.055
#define SRGB_GAMMA 2.4

float img_srgb_encode(float linear)
{
    double v = linear;
    if (!(v > 0.0)) return 0.0f; /* NaN too */
    if (v >= 1.0) return 1.0f;
    v = v <= SRGB_KNEE_LINEAR ? v * SRGB_SLOPE : (1.0 + SRGB_A) * pow(v, 1.0 / SRGB_GAMMA) - SRGB_A;
    return (float)v;
}

float img_srgb_decode(float code)
{
    double v = code;
    if (!(v > 0.0)) return 0.0f;
    if (v >= 1.0) return 1.0f;
    v = v <= SRGB_KNEE_CODE ? v / SRGB_SLOPE : pow((v + SRGB_A) / (1.0 + SRGB_A), SRGB_GAMMA);
    return (float)v;
}

void img_to_display(float *rgba, int has_alpha)
{
    float a = has_alpha ? rgba[3] : 1.0f;
    /* associated -> straight; a pixel without coverage keeps its colour (nothing to divide) */
    float k = a > 0.0f && a < 1.0f ? 1.0f / a : 1.0f;
    for (int c = 0; c < 3; c++) rgba[c] = img_srgb_encode(rgba[c] * k);
    if (has_alpha) rgba[3] = !(a > 0.0f) ? 0.0f : a > 1.0f ? 1.0f : a;
}

void img_from_display(float *rgba, int has_alpha)
{
    float a = has_alpha ? rgba[3] : 1.0f;
    for (int c = 0; c < 3; c++) rgba[c] = img_srgb_decode(rgba[c]) * (a < 1.0f ? a : 1.0f);
}
