/* fsutil.h: file-system helpers so that nothing partial is ever left behind.
 * Writers create "DIR/.NAME.tmpPID.EXT" (same folder, same extension so codecs recognise it),
 * write it fully, then fs_commit() renames it over NAME. */
#ifndef LDIR_FSUTIL_H
#define LDIR_FSUTIL_H

#include <stddef.h>
#include <stdio.h>

#include "core/err.h"

/* mkdir -p for the folder that will hold path (the part before the last '/'). */
int fs_mkdirs_for(const char *path, ldir_err *e);
/* mkdir -p dir. */
int fs_mkdirs(const char *dir, ldir_err *e);
/* Temporary sibling name of path (see above) into tmp[n]. */
int fs_tmp_name(const char *path, char *tmp, size_t n, ldir_err *e);
/* A writer's check of its destination, before it writes: path must be absent or a regular file
 * (or a symlink to one). Replacing a device, FIFO, socket or folder is refused with LDIR_EIO,
 * "not a regular file (a character device): refusing to replace it". fs_write_atomic, img_write
 * and fs_commit call it; so does any writer that opens its file itself. */
int fs_check_writable(const char *path, ldir_err *e);
/* rename(tmp, path) after fs_check_writable(path), fsync'd folder not required; on failure
 * removes tmp. */
int fs_commit(const char *tmp, const char *path, ldir_err *e);
int fs_exists(const char *path);
int fs_is_dir(const char *path);
/* Open path for reading only if it is a regular file (or a symlink to one): a FIFO, a device
 * (/dev/zero never ends, a FIFO blocks in open()), a socket or a folder is refused with
 * "not a regular file (a FIFO)" and LDIR_EIO; a missing file is LDIR_EMISSING. The open itself
 * never blocks (O_NONBLOCK, cleared once fstat says the file is regular). *fd gets the
 * descriptor (close it), or -1 on error. */
int fs_open_regular(const char *path, int *fd, ldir_err *e);
/* The same, as a stdio stream opened "rb"; *f is NULL on error. */
int fs_fopen_regular(const char *path, FILE **f, ldir_err *e);
/* 1 for "-": the standard output, wherever a file name is asked for (GNU convention). */
int fs_is_stdout(const char *path);
/* Write a whole buffer atomically; "-" writes it to stdout (flushed, errors checked). */
int fs_write_atomic(const char *path, const void *data, size_t len, ldir_err *e);
/* "a/b" + "c" -> "a/b/c" into out[n]; error if it does not fit. */
int fs_join(char *out, size_t n, const char *a, const char *b, ldir_err *e);
/* Put folder tmp in place as dst in one step: with dst present, the two are exchanged atomically
 * (renameat2 RENAME_EXCHANGE) and the old one, now at tmp, is removed; so dst is always either the
 * old or the new folder, never missing. Falls back to rename-aside on file systems without the
 * exchange. */
int fs_swap_dir(const char *tmp, const char *dst, ldir_err *e);
/* rm -rf (for replacing a whole output folder). */
int fs_remove_tree(const char *path);

#endif
