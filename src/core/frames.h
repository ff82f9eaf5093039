/* frames.h: frame numbers in file names and on the command line: one grammar for every command
 * (docs/conventions.md, "Frame patterns and frame specs").
 *
 * Patterns: the frame number's placeholder is the last of these in the path:
 *     @@@      a run of '@': that many digits at least (oiiotool, RV)
 *     #        one '#': 4 digits (oiiotool)
 *     ####     a run of two or more '#': that many digits (Nuke, Maya)
 *     %04d %d  printf: N digits (0: as many as needed)
 * A pattern without any gets ".####" before its extension (f.exr -> f.0007.exr). Other
 * placeholders stay as they are; "%%" is a literal '%'.
 *
 *     char name[1024];
 *     if (frames_name("out/f.%04d.exr", 7, name, sizeof name, &e)) ...   // out/f.0007.exr
 *
 * Frame specs (--frames): comma-separated items, each "K", "A-B" (inclusive) or "A-BxS" (every
 * S-th frame from A), non-negative decimals: "0-99x10,5,200-202". The set is ascending with
 * repeats dropped.
 *
 *     frame_list L = {0};
 *     if (frames_parse("0-9x3", &L, &e)) ...   // L.k = {0, 3, 6, 9}, L.n = 4
 *     frames_free(&L);
 */
#ifndef LDIR_FRAMES_H
#define LDIR_FRAMES_H

#include <stddef.h>

#include "core/err.h"

/* Frame numbers have at most 9 digits (they fit a long everywhere, and a file name's number
 * is read back unambiguously). */
#define FRAMES_MAX_NUMBER 999999999L
/* Most frames one spec may name: keeps a typo from allocating gigabytes. */
#define FRAMES_MAX_COUNT 10000000L
/* Digits of the placeholder "#" alone (oiiotool's rule). */
#define FRAMES_HASH_DIGITS 4

/* The pattern with its placeholder taken out: the frame's name is pre, the number with at least
 * width digits, suf. has_placeholder 0: the pattern had none (".####" was inserted). */
typedef struct frames_pat {
    char pre[1024], suf[1024];
    int width;
    int has_placeholder;
} frames_pat;

int frames_split(const char *pattern, frames_pat *p, ldir_err *e);
/* The file name of frame (0..FRAMES_MAX_NUMBER) in pattern; LDIR_ERANGE if it does not fit n. */
int frames_name(const char *pattern, long frame, char *out, size_t n, ldir_err *e);
/* 1 if pattern holds a frame placeholder of its own. */
int frames_has_placeholder(const char *pattern);

typedef struct frame_list {
    long n;
    long *k;  /* ascending, distinct; ldir_malloc'd (frames_free) */
} frame_list;

/* Parse a frame spec; LDIR_EUSAGE with a message naming the item for bad syntax, a step < 1,
 * B < A or a number above FRAMES_MAX_NUMBER; LDIR_ERANGE beyond FRAMES_MAX_COUNT frames. */
int frames_parse(const char *spec, frame_list *out, ldir_err *e);
/* Every frame 0..n-1 (n <= FRAMES_MAX_COUNT). */
int frames_all(long n, frame_list *out, ldir_err *e);
void frames_free(frame_list *l);

#endif
