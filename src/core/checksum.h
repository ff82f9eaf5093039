/* checksum.h: the file checksums of a dataset's integrity layer (docs/dataset-format.md).
 *
 * The checksum is CRC-32 (ISO 3309 / ITU-T V.42, the polynomial of zip and PNG; zlib's crc32),
 * written as 8 lowercase hex digits. It is there to catch damage (bit flips, truncation, a file
 * swapped for another), not tampering: a CRC detects every burst error up to 32 bits and all but
 * 2^-32 of the rest, and zlib computes it at a few GB/s, so verifying a file costs little beside
 * decoding it.
 *
 *     uint32_t crc;
 *     if (cksum_file("ds/dense/0000.exr", &crc, NULL, &e)) ...          // the file's CRC
 *     if (cksum_verify("ds/dense/0000.exr", want, &e)) ...              // LDIR_EFORMAT on mismatch
 *     char hex[CKSUM_HEX_LEN + 1]; cksum_format(crc, hex);              // "1a2b3c4d"
 *     if (cksum_parse(tok, &crc)) ...                                   // 8 hex digits, else -1
 */
#ifndef LDIR_CHECKSUM_H
#define LDIR_CHECKSUM_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define CKSUM_HEX_LEN 8

/* CRC-32 of n bytes, continuing from crc (start with 0). */
uint32_t cksum_update(uint32_t crc, const void *data, size_t n);
/* CRC-32 of the whole file (opened with fs_open_regular: a FIFO or a device is refused) and, if
 * size is not NULL, its length in bytes. Reads in 64 KiB blocks from the stack: no allocation,
 * safe in several threads at once. */
int cksum_file(const char *path, uint32_t *crc, uint64_t *size, ldir_err *e);
/* LDIR_EFORMAT "FILE: checksum mismatch (index says WANT, file has HAVE)" unless the file's CRC-32
 * is want; the errors of cksum_file otherwise. */
int cksum_verify(const char *path, uint32_t want, ldir_err *e);
/* crc as 8 lowercase hex digits and a NUL into out[CKSUM_HEX_LEN + 1]. */
void cksum_format(uint32_t crc, char *out);
/* 0 and *crc if s is exactly 8 hex digits (either case), else -1. */
int cksum_parse(const char *s, uint32_t *crc);

#endif
