/* vpipe.c: ordered parallel map (vpipe.h). Item i lives in slot i % window; a worker may take item
 * `next` only while next < consumed + window, so the items in flight always own distinct slots and
 * at most `window` slots' worth of memory is held, however far the workers could run ahead. */
#include "prep/vpipe.h"

#include <pthread.h>
#include <string.h>

#include "core/alloc.h"
#include "core/interrupt.h"

enum { VPIPE_FREE, VPIPE_BUSY, VPIPE_READY };

typedef struct vpipe {
    pthread_mutex_t mu;
    pthread_cond_t cv_take, cv_ready; /* a slot was freed / an item finished */
    int n, window;
    size_t slot_size;
    unsigned char *slots;
    int *state, *rc;
    ldir_err *err;
    int next, consumed;
    int limit;                        /* items >= limit are not started (after a failure) */
    int stop;
    vpipe_work_fn work;
    void *ctx;
} vpipe;

static void *vpipe_slot(const vpipe *p, int item)
{
    return p->slots + (size_t)(item % p->window) * p->slot_size;
}

static void *vpipe_worker(void *arg)
{
    vpipe *p = arg;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (!p->stop && p->next < p->limit && p->next >= p->consumed + p->window)
            pthread_cond_wait(&p->cv_take, &p->mu);
        if (p->stop || p->next >= p->limit) break;
        const int item = p->next++, s = item % p->window;
        p->state[s] = VPIPE_BUSY;
        pthread_mutex_unlock(&p->mu);
        const int rc = p->work(p->ctx, item, vpipe_slot(p, item), &p->err[s]);
        pthread_mutex_lock(&p->mu);
        p->rc[s] = rc;
        p->state[s] = VPIPE_READY;
        if (rc && item + 1 < p->limit) p->limit = item + 1; /* nothing after a failure starts */
        pthread_cond_broadcast(&p->cv_ready);
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

static int vpipe_interrupted(const vpipe_opts *o, ldir_err *e)
{
    if (!interrupt_pending()) return 0;
    return err_set(e, LDIR_EINTERRUPTED, o->interrupt_what, 0, "interrupted");
}

static int vpipe_sequential(int n, size_t slot_size, vpipe_work_fn work, vpipe_done_fn done,
                            vpipe_clear_fn clear, void *ctx, const vpipe_opts *o, ldir_err *e)
{
    void *slot = ldir_calloc(1, slot_size ? slot_size : 1);
    int rc = 0;
    if (!slot) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    for (int i = 0; i < n && !rc; i++) {
        if ((rc = vpipe_interrupted(o, e))) break;
        memset(slot, 0, slot_size);
        rc = work(ctx, i, slot, e);
        if (!rc) rc = done(ctx, i, slot, e);
        clear(ctx, slot);
    }
    ldir_free(slot);
    return rc;
}

int vpipe_run(int n, size_t slot_size, vpipe_work_fn work, vpipe_done_fn done, vpipe_clear_fn clear,
              void *ctx, const vpipe_opts *o, ldir_err *e)
{
    static const vpipe_opts defaults = {0};
    if (!o) o = &defaults;
    LDIR_ASSERT(n >= 0 && work && done && clear);
    LDIR_ASSERT(o->threads >= 0 && o->threads <= VPIPE_MAX_THREADS && o->window >= 0);
    if (o->threads <= 1 || n <= 1)
        return vpipe_sequential(n, slot_size, work, done, clear, ctx, o, e);

    vpipe p = {.n = n, .slot_size = slot_size ? slot_size : 1, .limit = n, .work = work, .ctx = ctx};
    p.window = o->window ? o->window : 2 * o->threads;
    if (p.window > n) p.window = n;
    pthread_t th[VPIPE_MAX_THREADS];
    int nth = 0, rc = 0;
    size_t bytes;
    if (alloc_size3((size_t)p.window, p.slot_size, 1, &bytes))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "vpipe: %d slots of %zu bytes", p.window, slot_size);
    p.slots = ldir_calloc(bytes, 1);
    p.state = ldir_calloc((size_t)p.window, sizeof *p.state);
    p.rc = ldir_calloc((size_t)p.window, sizeof *p.rc);
    p.err = ldir_calloc((size_t)p.window, sizeof *p.err);
    if (!p.slots || !p.state || !p.rc || !p.err) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
        goto free_mem;
    }
    if (pthread_mutex_init(&p.mu, NULL)) {
        rc = err_set(e, LDIR_EIO, NULL, 0, "vpipe: cannot make a mutex");
        goto free_mem;
    }
    if (pthread_cond_init(&p.cv_take, NULL)) {
        rc = err_set(e, LDIR_EIO, NULL, 0, "vpipe: cannot make a condition variable");
        goto free_mutex;
    }
    if (pthread_cond_init(&p.cv_ready, NULL)) {
        rc = err_set(e, LDIR_EIO, NULL, 0, "vpipe: cannot make a condition variable");
        goto free_take;
    }
    int prc = 0;
    for (int k = 0; k < o->threads; k++) {
        if ((prc = pthread_create(&th[nth], NULL, vpipe_worker, &p))) break;
        nth++;
    }
    if (nth == 0) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "vpipe: cannot start a thread: %s", err_thread_why(prc));
        goto free_cond;
    }
    for (int i = 0; i < n && !rc; i++) {
        if ((rc = vpipe_interrupted(o, e))) break;
        const int s = i % p.window;
        pthread_mutex_lock(&p.mu);
        while (p.state[s] != VPIPE_READY) pthread_cond_wait(&p.cv_ready, &p.mu);
        pthread_mutex_unlock(&p.mu);
        void *slot = vpipe_slot(&p, i);
        if (p.rc[s]) {
            rc = p.rc[s];
            if (e) *e = p.err[s];
        } else {
            rc = done(ctx, i, slot, e);
        }
        clear(ctx, slot);
        memset(slot, 0, p.slot_size);
        pthread_mutex_lock(&p.mu);
        memset(&p.err[s], 0, sizeof p.err[s]);
        p.state[s] = VPIPE_FREE;
        p.consumed++;
        pthread_cond_broadcast(&p.cv_take);
        pthread_mutex_unlock(&p.mu);
    }
    pthread_mutex_lock(&p.mu);
    p.stop = 1;
    pthread_cond_broadcast(&p.cv_take);
    pthread_mutex_unlock(&p.mu);
    for (int k = 0; k < nth; k++) pthread_join(th[k], NULL);
    for (int s = 0; s < p.window; s++) /* finished after a failure, never consumed */
        if (p.state[s] == VPIPE_READY) clear(ctx, p.slots + (size_t)s * p.slot_size);
free_cond:
    pthread_cond_destroy(&p.cv_ready);
free_take:
    pthread_cond_destroy(&p.cv_take);
free_mutex:
    pthread_mutex_destroy(&p.mu);
free_mem:
    ldir_free(p.slots);
    ldir_free(p.state);
    ldir_free(p.rc);
    ldir_free(p.err);
    return rc;
}
