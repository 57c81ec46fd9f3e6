/* msgs/host/rt.c - see rt.h. */
#define _GNU_SOURCE /* cpu_set_t, sched_setaffinity (glibc, Linux) */
#include "msgs/host/rt.h"

#include <dirent.h>
#include <errno.h>
#include <sched.h>
#include <stdlib.h>
#include <sys/types.h>
#include <signal.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

int rt_sleep_until(uint64_t deadline_ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(deadline_ns / 1000000000u);
    ts.tv_nsec = (long)(deadline_ns % 1000000000u);
    return clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
}

void rt_on_signal(int sig, void (*handler)(int))
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    (void)sigaction(sig, &sa, NULL);
}

void rt_on_stop_signals(void (*handler)(int))
{
    rt_on_signal(SIGINT, handler);
    rt_on_signal(SIGTERM, handler);
}

void rt_setup(int priority, rt_grant_t *out)
{
    memset(out, 0, sizeof *out);
    /* What is mapped now is locked and faulted in (MCL_CURRENT); what is mapped later is locked
     * only page by page as it is first touched (MCL_FUTURE | MCL_ONFAULT, a separate call so the
     * current mappings keep their pages). An allocation nobody touches then costs neither time
     * nor memory: liblcm allocates the full size a fragment header announces (up to 2^28 bytes)
     * and writes only the fragments that arrive; with plain MCL_FUTURE the kernel faulted in the
     * whole allocation at once, in both processes. */
    if (mlockall(MCL_CURRENT) == 0) {
        out->mlock_granted = 1;
        if (mlockall(MCL_FUTURE | MCL_ONFAULT) != 0) {
            out->mlock_future_errno = errno;
        }
    } else {
        out->mlock_errno = errno;
    }
    if (priority > 0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = priority;
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            out->fifo_granted = 1;
        } else {
            out->fifo_errno = errno;
        }
    }
}

int rt_pin_cpu(int cpu)
{
    cpu_set_t set;
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
        return EINVAL;
    }
    CPU_ZERO(&set);
    CPU_SET((size_t)cpu, &set);
    DIR *d = opendir("/proc/self/task");
    if (d == NULL) {
        return sched_setaffinity(0, sizeof set, &set) == 0 ? 0 : errno;
    }
    int err = 0;
    const struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        char *end;
        const long tid = strtol(e->d_name, &end, 10);
        if (end == e->d_name || *end != '\0' || tid <= 0) {
            continue; /* "." and ".." */
        }
        if (sched_setaffinity((pid_t)tid, sizeof set, &set) != 0 && err == 0 && errno != ESRCH) {
            err = errno; /* ESRCH: the thread ended meanwhile */
        }
    }
    (void)closedir(d);
    return err;
}
