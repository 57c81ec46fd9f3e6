/*
 * msgs/host/recorder.h - streaming, crash-consistent CSV recording for the 1 kHz loops of both
 * processes (the controller's ctl.csv and timing.csv, the simulator's plant.csv).
 *
 * The loop never blocks on I/O and never allocates: it fills fixed-size records in a ring that
 * is allocated and touched at open, and a writer thread drains the ring to the files every
 * period_ms (100 ms). Memory is bounded by the ring, whatever the run's length.
 *
 * Records: the loop asks for the next slot (recorder_next), fills it and commits it
 * (recorder_commit). A committed record stays writable for `grace` more commits (a late answer
 * filling in a cycle's round trip: recorder_slot); the writer formats only records older than
 * that, so the two threads never touch the same record. The counters are exchanged with atomic
 * loads and stores (acquire/release); the ring itself needs no lock.
 *
 * What survives a crash: every period_ms the rows of the final records are written with write(2)
 * in whole rows, so after kill -9 at most period_ms + grace periods of records are missing (100 +
 * 100 ms for the programs' settings), and a file ends on a whole row unless the kill hit inside
 * one write(2) (then its last line is partial: the readers in tools/ drop a trailing partial line).
 *
 * Failure: a write that fails (ENOSPC, EIO, ...) or writes short truncates that file back to its
 * last whole row, prints ONE line "PROG: cannot write PATH: REASON; recording stopped after N
 * rows" on stderr and stops recording (later records are dropped and counted); the loop is never
 * told to stop, so the control and the safe stops go on. The ring full (the disk slower than the
 * loop for capacity records): records dropped and counted, the loop goes on.
 *
 * Host (OS) code: POSIX threads, <unistd.h>; linked into libmsgslink.a. One recorder per set of
 * files; the loop thread calls next/commit/slot/count, any thread open/close.
 */
#ifndef MSGS_HOST_RECORDER_H
#define MSGS_HOST_RECORDER_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#define RECORDER_MAX_FILES 2u
#define RECORDER_ROW_MAX 1024u    /* longest row a format callback may write */

/* Formats record rec (its index counts from 0 at open) as one row of file k, '\n' included, into
 * buf (RECORDER_ROW_MAX bytes). Returns the length, 0 to write nothing for it. Runs on the writer
 * thread. */
typedef size_t (*recorder_format_fn)(void *user, unsigned k, const void *rec, size_t index,
                                     char *buf, size_t n);

typedef struct {
    const char *prog;                         /* for the error line */
    size_t rec_size;                          /* bytes per record */
    size_t capacity;                          /* records in the ring (> grace + writer period) */
    size_t grace;                             /* commits after which a record is final */
    unsigned period_ms;                       /* writer wake-up, 0: 100 */
    unsigned n_files;                         /* 1..RECORDER_MAX_FILES */
    const char *paths[RECORDER_MAX_FILES];
    const char *headers[RECORDER_MAX_FILES];  /* first line of each file, '\n' included */
    recorder_format_fn format;
    void *user;
} recorder_cfg_t;

typedef struct {
    recorder_cfg_t cfg;
    unsigned char *ring;
    int fd[RECORDER_MAX_FILES];
    char path[RECORDER_MAX_FILES][1200];
    uint64_t committed;   /* records committed by the loop (atomic) */
    uint64_t written;     /* records formatted and written by the writer (atomic) */
    uint64_t dropped;     /* records the loop could not store (ring full, recording stopped) */
    int failed;           /* recording stopped on a write error (atomic) */
    int stop;             /* close asked the writer to drain and end (atomic) */
    int opened;           /* recorder_open ran and recorder_close did not yet */
    int started;
    pthread_t thread;
    char *buf;            /* the writer's formatting buffer */
    size_t buf_len;
} recorder_t;

/* Opens (creates, truncates) the files, writes their headers, allocates and touches the ring and
 * starts the writer. Returns 0, or -1 with a one-line reason in err (the caller prints it with
 * its program name and exits 2). */
int recorder_open(recorder_t *self, const recorder_cfg_t *cfg, char *err, size_t err_len);

/* The slot of the next record (zeroed), or NULL when it cannot be stored (ring full or recording
 * stopped: counted in dropped; the loop goes on without a record). O(1), never blocks. */
void *recorder_next(recorder_t *self);

/* The slot returned by recorder_next is complete. */
void recorder_commit(recorder_t *self);

/* Record `index` if it is still writable (committed less than grace commits ago, or the one being
 * filled), else NULL. */
void *recorder_slot(recorder_t *self, uint64_t index);

/* Records committed so far (the index of the next one). */
uint64_t recorder_count(const recorder_t *self);

/* Drains every committed record, stops the writer, closes the files. Returns 0, or -1 when
 * recording failed at any point (the line was printed then). Safe on a recorder that failed to
 * open or is closed. Frees the ring. */
int recorder_close(recorder_t *self);

/* The header line of a per-period CSV file for n_joints joints (ctl.csv, plant.csv, the
 * harness's log: the files of the link messages' values): cols is a NULL-terminated list of
 * column names; a name holding "%u" (once, nothing else after a '%') is a per-joint column,
 * written once per joint with the joint's number 1..n_joints in place of the %u, the others
 * once, all joined by ','; then '\n'. With n_joints = 2 a file's names give its two-joint header
 * unchanged ("q%u_rad" -> "q1_rad,q2_rad"). Returns the length written (NUL-terminated), or 0
 * with buf "" when it does not fit in len, n_joints is outside 1..RECORDER_MAX_JOINTS or a name
 * has another '%'. No heap; O(total length). */
#define RECORDER_MAX_JOINTS 4u /* WIRE_MAX_JOINTS (msgs/wire.h) */
size_t recorder_header(char *buf, size_t len, const char *const *cols, unsigned n_joints);

#endif /* MSGS_HOST_RECORDER_H */
