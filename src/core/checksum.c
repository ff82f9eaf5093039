/* checksum.c: CRC-32 of buffers and files through zlib (see checksum.h). */
#include "core/checksum.h"

#include <errno.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "core/fsutil.h"

uint32_t cksum_update(uint32_t crc, const void *data, size_t n)
{
    const unsigned char *p = data;
    uLong c = crc;
    while (n > 0) { /* zlib takes uInt lengths */
        const uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, p, k);
        p += k;
        n -= k;
    }
    return (uint32_t)c;
}

int cksum_file(const char *path, uint32_t *crc, uint64_t *size, ldir_err *e)
{
    int fd;
    int rc = fs_open_regular(path, &fd, e);
    if (rc) return rc;
    unsigned char buf[65536];
    uint32_t c = 0;
    uint64_t total = 0;
    for (;;) {
        const ssize_t n = read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const int er = errno;
            close(fd);
            return err_set(e, LDIR_EIO, path, 0, "read error: %s", strerror(er));
        }
        if (n == 0) break;
        c = cksum_update(c, buf, (size_t)n);
        total += (uint64_t)n;
    }
    close(fd);
    *crc = c;
    if (size) *size = total;
    return 0;
}

int cksum_verify(const char *path, uint32_t want, ldir_err *e)
{
    uint32_t have;
    int rc = cksum_file(path, &have, NULL, e);
    if (rc) return rc;
    if (have != want)
        return err_set(e, LDIR_EFORMAT, path, 0, "checksum mismatch (index says %08x, file has %08x)",
                       (unsigned)want, (unsigned)have);
    return 0;
}

void cksum_format(uint32_t crc, char *out)
{
    static const char hex[] = "0123456789abcdef";
    for (int k = 0; k < CKSUM_HEX_LEN; k++) out[k] = hex[(crc >> (28 - 4 * k)) & 15u];
    out[CKSUM_HEX_LEN] = 0;
}

int cksum_parse(const char *s, uint32_t *crc)
{
    uint32_t c = 0;
    for (int k = 0; k < CKSUM_HEX_LEN; k++) {
        const char ch = s[k];
        unsigned d;
        if (ch >= '0' && ch <= '9') d = (unsigned)(ch - '0');
        else if (ch >= 'a' && ch <= 'f') d = (unsigned)(ch - 'a' + 10);
        else if (ch >= 'A' && ch <= 'F') d = (unsigned)(ch - 'A' + 10);
        else return -1;
        c = (c << 4) | d;
    }
    if (s[CKSUM_HEX_LEN] != 0) return -1;
    *crc = c;
    return 0;
}
