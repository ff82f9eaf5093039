/* prep_source.h: adaptive/source.txt, prep's index: what an adaptive/ folder was made from and
 * what it holds (docs/prep-pipeline.md). The renderer refuses an adaptive/ that was not made from
 * its dataset's exact views, or whose files are not the ones prep wrote.
 *
 * Version 2 (written now), the shared lexical rules (core/lex.h):
 *     ldir-source 2
 *     dataset HEX16          dataset_fingerprint of the dataset read (views.txt, scene.scene, sizes)
 *     scene CRC              CRC-32 of its scene.scene ("-": it has none, an import)
 *     views N                the dataset's view count
 *     view I SET CRC         per view, in order: its set (sparse/dense) and CRC-32 as views.txt gave
 *                            them ("-": a version 1 index, no CRC)
 *     file NAME CRC          per file of adaptive/ the renderer reads (patches.bin, lookup.bin)
 *     checksum CRC           CRC-32 of every byte before this last line
 * Version 1 ("ldir-source 1 HEX16", the fingerprint alone) is still read.
 *
 *     prep_source_write(".adaptive.tmp123", &ds, &e);   // after patches.bin and lookup.bin
 *     prep_source_check("DATASET/adaptive", &ds, &e);    // before the renderer opens them
 */
#ifndef LDIR_PREP_SOURCE_H
#define LDIR_PREP_SOURCE_H

#include "data/dataset.h"
#include "core/err.h"

#define PREP_SOURCE_VERSION 2

/* Write DIR/source.txt for ds; sums DIR/patches.bin and DIR/lookup.bin as they are on disk. */
int prep_source_write(const char *dir, const dataset *ds, ldir_err *e);
/* DIR (an adaptive/ folder) against ds, before any of its files is parsed: the views prep read
 * must be ds's (its scene: "was prepped from other data: another scene (...)"; the count, each
 * view's set and CRC: "view 4 (dense/0004.exr) is not the one prep read (...): the dataset was
 * captured or imported again after prep"), the fingerprint must be ds's ("was prepped from other
 * data"), and each listed file must have its CRC ("DIR/patches.bin:
 * checksum mismatch (index says X, file has Y)"). Every refusal ends "run ldir prep again" where
 * that is the cure. A folder without source.txt (an older ldir's) passes with a warning. */
int prep_source_check(const char *dir, const dataset *ds, ldir_err *e);

#endif
