/* recorder.c - streaming CSV recording with a writer thread; see recorder.h. */
#include "msgs/host/recorder.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define BATCH 256u /* records formatted per write(2) call at most */

static uint64_t load(const uint64_t *p)
{
    return __atomic_load_n(p, __ATOMIC_ACQUIRE);
}
static void store(uint64_t *p, uint64_t v)
{
    __atomic_store_n(p, v, __ATOMIC_RELEASE);
}
static int load_i(const int *p)
{
    return __atomic_load_n(p, __ATOMIC_ACQUIRE);
}
static void store_i(int *p, int v)
{
    __atomic_store_n(p, v, __ATOMIC_RELEASE);
}

static unsigned char *slot_at(const recorder_t *self, uint64_t index)
{
    return self->ring + (size_t)(index % self->cfg.capacity) * self->cfg.rec_size;
}

/* Writes all of buf to fd (retrying EINTR and short writes). 0, or the errno (ENOSPC for a write
 * that made no progress). */
static int write_all(int fd, const char *buf, size_t len)
{
    while (len > 0u) {
        const ssize_t w = write(fd, buf, len);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            return w < 0 ? errno : ENOSPC;
        }
        buf += w;
        len -= (size_t)w;
    }
    return 0;
}

/* Formats records [from, to) of file k and writes them. On failure: the file back to its last
 * whole row, one line, recording stopped. */
static int flush_file(recorder_t *self, unsigned k, uint64_t from, uint64_t to)
{
    size_t len = 0;
    for (uint64_t i = from; i < to; ++i) {
        len += self->cfg.format(self->cfg.user, k, slot_at(self, i), (size_t)i, self->buf + len,
                                RECORDER_ROW_MAX);
    }
    if (len == 0u) {
        return 0;
    }
    const off_t at = lseek(self->fd[k], 0, SEEK_CUR);
    const int e = write_all(self->fd[k], self->buf, len);
    if (e == 0) {
        return 0;
    }
    if (at >= 0) {
        (void)ftruncate(self->fd[k], at); /* the partial rows of this write go */
        (void)lseek(self->fd[k], at, SEEK_SET);
    }
    fprintf(stderr, "%s: cannot write %s: %s; recording stopped after %llu rows\n", self->cfg.prog,
            self->path[k], strerror(e), (unsigned long long)from);
    store_i(&self->failed, 1);
    return -1;
}

/* Writes every final record (all committed ones when draining). */
static void drain(recorder_t *self, int all)
{
    const uint64_t c = load(&self->committed);
    const uint64_t end = all ? c : (c > self->cfg.grace ? c - self->cfg.grace : 0u);
    uint64_t w = load(&self->written);
    while (w < end && !load_i(&self->failed)) {
        const uint64_t to = end - w > BATCH ? w + BATCH : end;
        for (unsigned k = 0; k < self->cfg.n_files && !load_i(&self->failed); ++k) {
            (void)flush_file(self, k, w, to);
        }
        w = to;
        store(&self->written, w);
    }
}

static void *writer(void *arg)
{
    recorder_t *self = arg;
    const unsigned ms = self->cfg.period_ms ? self->cfg.period_ms : 100u;
    const struct timespec ts = {(time_t)(ms / 1000u), (long)(ms % 1000u) * 1000000L};
    while (!load_i(&self->stop)) {
        (void)nanosleep(&ts, NULL);
        drain(self, 0);
    }
    drain(self, 1);
    return NULL;
}

int recorder_open(recorder_t *self, const recorder_cfg_t *cfg, char *err, size_t err_len)
{
    memset(self, 0, sizeof *self);
    self->fd[0] = self->fd[1] = -1;
    self->opened = 1;
    self->cfg = *cfg;
    if (cfg->n_files < 1u || cfg->n_files > RECORDER_MAX_FILES || cfg->rec_size == 0u ||
        cfg->capacity <= cfg->grace || cfg->format == NULL) {
        (void)snprintf(err, err_len, "recorder: bad configuration");
        return -1;
    }
    self->buf_len = (size_t)BATCH * RECORDER_ROW_MAX;
    self->ring = calloc(cfg->capacity, cfg->rec_size);
    self->buf = malloc(self->buf_len);
    if (self->ring == NULL || self->buf == NULL) {
        (void)snprintf(err, err_len, "cannot allocate the record ring (%zu records)", cfg->capacity);
        (void)recorder_close(self);
        return -1;
    }
    memset(self->ring, 0, cfg->capacity * cfg->rec_size); /* touched: resident before mlockall */
    memset(self->buf, 0, self->buf_len);
    for (unsigned k = 0; k < cfg->n_files; ++k) {
        (void)snprintf(self->path[k], sizeof self->path[k], "%s", cfg->paths[k]);
        self->fd[k] = open(cfg->paths[k], O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
        const int e = self->fd[k] < 0 ? errno
                                      : write_all(self->fd[k], cfg->headers[k], strlen(cfg->headers[k]));
        if (e != 0) {
            (void)snprintf(err, err_len, "cannot write %s: %s", cfg->paths[k], strerror(e));
            (void)recorder_close(self);
            return -1;
        }
    }
    /* a small stack: mlockall(MCL_CURRENT) after this pins the whole mapping */
    pthread_attr_t attr;
    const int ok = pthread_attr_init(&attr) == 0 && pthread_attr_setstacksize(&attr, 256u * 1024u) == 0 &&
                   pthread_create(&self->thread, &attr, writer, self) == 0;
    (void)pthread_attr_destroy(&attr);
    if (!ok) {
        (void)snprintf(err, err_len, "cannot start the recording thread");
        (void)recorder_close(self);
        return -1;
    }
    self->started = 1;
    return 0;
}

void *recorder_next(recorder_t *self)
{
    const uint64_t c = self->committed; /* only this thread writes it */
    if (self->ring == NULL || load_i(&self->failed) || c - load(&self->written) >= self->cfg.capacity) {
        self->dropped++;
        return NULL;
    }
    unsigned char *p = slot_at(self, c);
    memset(p, 0, self->cfg.rec_size);
    return p;
}

void recorder_commit(recorder_t *self)
{
    store(&self->committed, self->committed + 1u);
}

void *recorder_slot(recorder_t *self, uint64_t index)
{
    const uint64_t c = self->committed;
    if (self->ring == NULL || index > c || c - index > self->cfg.grace) {
        return NULL;
    }
    return slot_at(self, index);
}

uint64_t recorder_count(const recorder_t *self)
{
    return self->committed;
}

int recorder_close(recorder_t *self)
{
    if (!self->opened) {
        return 0; /* never opened (or closed): nothing of ours to close */
    }
    self->opened = 0;
    if (self->started) {
        store_i(&self->stop, 1);
        (void)pthread_join(self->thread, NULL);
        self->started = 0;
    }
    int rc = load_i(&self->failed) ? -1 : 0;
    for (unsigned k = 0; k < RECORDER_MAX_FILES; ++k) {
        if (self->fd[k] >= 0 && close(self->fd[k]) != 0 && rc == 0) {
            fprintf(stderr, "%s: cannot write %s: %s\n", self->cfg.prog, self->path[k], strerror(errno));
            rc = -1;
        }
        self->fd[k] = -1;
    }
    free(self->buf);
    free(self->ring);
    self->buf = NULL;
    self->ring = NULL;
    return rc;
}

/* One column name: name as it is, or with its "%u" replaced by joint (joint > 0). -1 if it does
 * not fit in len - pos bytes (with the NUL) or has a '%' other than one "%u". */
static int put_name(char *buf, size_t len, size_t *pos, const char *name, unsigned joint)
{
    const char *pct = strchr(name, '%');
    int w;
    if (pct != NULL && (pct[1] != 'u' || strchr(pct + 2, '%') != NULL)) {
        return -1;
    }
    w = pct == NULL ? snprintf(buf + *pos, len - *pos, "%s", name)
                    : snprintf(buf + *pos, len - *pos, "%.*s%u%s", (int)(pct - name), name, joint,
                               pct + 2);
    if (w < 0 || (size_t)w >= len - *pos) {
        return -1;
    }
    *pos += (size_t)w;
    return 0;
}

size_t recorder_header(char *buf, size_t len, const char *const *cols, unsigned n_joints)
{
    size_t pos = 0u;
    unsigned k, j;
    if (len == 0u) {
        return 0u;
    }
    buf[0] = '\0';
    if (n_joints < 1u || n_joints > RECORDER_MAX_JOINTS) {
        return 0u;
    }
    for (k = 0u; cols[k] != NULL; k++) {
        const unsigned reps = strchr(cols[k], '%') != NULL ? n_joints : 1u;
        for (j = 1u; j <= reps; j++) {
            if ((pos > 0u && put_name(buf, len, &pos, ",", 0u) != 0) ||
                put_name(buf, len, &pos, cols[k], j) != 0) {
                buf[0] = '\0';
                return 0u;
            }
        }
    }
    if (put_name(buf, len, &pos, "\n", 0u) != 0) {
        buf[0] = '\0';
        return 0u;
    }
    return pos;
}
