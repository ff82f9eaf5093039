/* fsutil.c: atomic writes and paths (see fsutil.h). */
#define _GNU_SOURCE /* renameat2 (glibc >= 2.28) */
#include "core/fsutil.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int fs_is_stdout(const char *path)
{
    return path[0] == '-' && path[1] == 0;
}

int fs_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

int fs_is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* What a non-regular file is, for messages. */
static const char *fs_kind(mode_t m)
{
    if (S_ISDIR(m)) return "a folder";
    if (S_ISFIFO(m)) return "a FIFO";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISSOCK(m)) return "a socket";
    return "not a plain file";
}

int fs_open_regular(const char *path, int *fd, ldir_err *e)
{
    *fd = -1;
    int d = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC); /* a tty must not become ours */
    if (d < 0 && errno == ENOENT) return err_set(e, LDIR_EMISSING, path, 0, "no such file");
    if (d < 0) return err_set(e, LDIR_EIO, path, 0, "cannot open: %s", strerror(errno));
    struct stat st;
    if (fstat(d, &st) != 0) {
        int er = errno;
        close(d);
        return err_set(e, LDIR_EIO, path, 0, "cannot stat: %s", strerror(er));
    }
    if (!S_ISREG(st.st_mode)) {
        close(d);
        return err_set(e, LDIR_EIO, path, 0, "not a regular file (%s)", fs_kind(st.st_mode));
    }
    int fl = fcntl(d, F_GETFL);
    if (fl < 0 || fcntl(d, F_SETFL, fl & ~O_NONBLOCK) != 0) {
        int er = errno;
        close(d);
        return err_set(e, LDIR_EIO, path, 0, "cannot open: %s", strerror(er));
    }
    *fd = d;
    return 0;
}

int fs_fopen_regular(const char *path, FILE **f, ldir_err *e)
{
    *f = NULL;
    int d;
    int rc = fs_open_regular(path, &d, e);
    if (rc) return rc;
    *f = fdopen(d, "rb");
    if (!*f) {
        int er = errno;
        close(d);
        return err_set(e, LDIR_EIO, path, 0, "cannot open: %s", strerror(er));
    }
    return 0;
}

int fs_check_writable(const char *path, ldir_err *e)
{
    struct stat st;
    if (stat(path, &st) != 0) return 0; /* absent (or unreachable: the write itself says why) */
    if (!S_ISREG(st.st_mode))
        return err_set(e, LDIR_EIO, path, 0, "not a regular file (%s): refusing to replace it",
                       fs_kind(st.st_mode));
    return 0;
}

int fs_mkdirs(const char *dir, ldir_err *e)
{
    char buf[4096];
    size_t n = strlen(dir);
    if (n == 0) return 0;
    if (n >= sizeof buf) return err_set(e, LDIR_ERANGE, dir, 0, "path too long");
    memcpy(buf, dir, n + 1);
    for (char *p = buf + 1; ; p++) {
        if (*p == '/' || *p == 0) {
            char c = *p;
            *p = 0;
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return err_set(e, LDIR_EIO, buf, 0, "cannot create folder: %s", strerror(errno));
            if (!fs_is_dir(buf)) return err_set(e, LDIR_EIO, buf, 0, "exists and is not a folder");
            *p = c;
            if (c == 0) break;
        }
    }
    return 0;
}

int fs_mkdirs_for(const char *path, ldir_err *e)
{
    const char *slash = strrchr(path, '/');
    if (!slash || slash == path) return 0;
    char buf[4096];
    size_t n = (size_t)(slash - path);
    if (n >= sizeof buf) return err_set(e, LDIR_ERANGE, path, 0, "path too long");
    memcpy(buf, path, n);
    buf[n] = 0;
    return fs_mkdirs(buf, e);
}

int fs_tmp_name(const char *path, char *tmp, size_t n, ldir_err *e)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    int dirlen = (int)(base - path);
    int stemlen = dot ? (int)(dot - base) : (int)strlen(base);
    int r = snprintf(tmp, n, "%.*s.%.*s.tmp%ld%s", dirlen, path, stemlen, base, (long)getpid(),
                     dot ? dot : "");
    if (r < 0 || (size_t)r >= n) return err_set(e, LDIR_ERANGE, path, 0, "path too long");
    return 0;
}

int fs_commit(const char *tmp, const char *path, ldir_err *e)
{
    int rc = fs_check_writable(path, e);
    if (rc) {
        unlink(tmp);
        return rc;
    }
    if (rename(tmp, path) != 0) {
        int er = errno;
        unlink(tmp);
        return err_set(e, LDIR_EIO, path, 0, "cannot rename into place: %s", strerror(er));
    }
    return 0;
}

int fs_write_atomic(const char *path, const void *data, size_t len, ldir_err *e)
{
    if (fs_is_stdout(path)) {
        if (fwrite(data, 1, len, stdout) != len || fflush(stdout) != 0)
            return err_set(e, LDIR_EIO, "standard output", 0, "write failed: %s", strerror(errno ? errno : EIO));
        return 0;
    }
    char tmp[4096];
    int rc = fs_check_writable(path, e);
    if (rc) return rc;
    if (fs_mkdirs_for(path, e) || fs_tmp_name(path, tmp, sizeof tmp, e)) return e ? e->code : -1;
    FILE *f = fopen(tmp, "wb");
    if (!f) return err_set(e, LDIR_EIO, path, 0, "cannot write: %s", strerror(errno));
    size_t w = fwrite(data, 1, len, f);
    int bad = (w != len) | (fflush(f) != 0);
    int er = errno;
    bad |= fclose(f) != 0;
    if (bad) {
        unlink(tmp);
        return err_set(e, LDIR_EIO, path, 0, "write failed: %s", strerror(er ? er : EIO));
    }
    return fs_commit(tmp, path, e);
}

int fs_join(char *out, size_t n, const char *a, const char *b, ldir_err *e)
{
    size_t la = strlen(a);
    int r = snprintf(out, n, "%s%s%s", a, (la && a[la - 1] == '/') ? "" : "/", b);
    if (r < 0 || (size_t)r >= n) return err_set(e, LDIR_ERANGE, a, 0, "path too long");
    return 0;
}

int fs_swap_dir(const char *tmp, const char *dst, ldir_err *e)
{
    if (!fs_exists(dst)) {
        if (rename(tmp, dst) != 0)
            return err_set(e, LDIR_EIO, dst, 0, "cannot rename into place: %s", strerror(errno));
        return 0;
    }
    if (renameat2(AT_FDCWD, tmp, AT_FDCWD, dst, RENAME_EXCHANGE) == 0) {
        fs_remove_tree(tmp); /* tmp now holds the old folder */
        return 0;
    }
    if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP)
        return err_set(e, LDIR_EIO, dst, 0, "cannot exchange with the new folder: %s",
                       strerror(errno));
    /* No exchange here: move the old one aside first, so a failure can put it back. */
    char old[4096];
    if (snprintf(old, sizeof old, "%s.old", tmp) >= (int)sizeof old)
        return err_set(e, LDIR_ERANGE, dst, 0, "path too long");
    fs_remove_tree(old);
    if (rename(dst, old) != 0)
        return err_set(e, LDIR_EIO, dst, 0, "cannot move the old folder aside: %s", strerror(errno));
    if (rename(tmp, dst) != 0) {
        int er = errno;
        (void)rename(old, dst);
        return err_set(e, LDIR_EIO, dst, 0, "cannot rename into place: %s", strerror(er));
    }
    fs_remove_tree(old);
    return 0;
}

static int rm_cb(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb; (void)flag; (void)ftw;
    return remove(p);
}

int fs_remove_tree(const char *path)
{
    if (!fs_exists(path)) return 0;
    return nftw(path, rm_cb, 16, FTW_DEPTH | FTW_PHYS);
}
