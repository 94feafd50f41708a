/*
 * Helpers for the tests of failing writes and hostile input:
 *
 *   sw_test_bounded()    runs a function in a child process and waits at
 *                        most a given time: a hang (a deadlock, an endless
 *                        read) becomes a test failure, never a stuck suite.
 *                        The child's return value and message come back
 *                        through shared memory.
 *   sw_test_fullfs_*()   a small tmpfs, filled to a given number of free
 *                        bytes, for full-disk writes. It needs root (mount);
 *                        elsewhere the caller skips with the reason given.
 *                        The mount is made in a private mount namespace of
 *                        the test process, so it disappears with the process
 *                        even if the test dies before its teardown.
 */
#ifndef SW_TEST_BOUNDED_H
#define SW_TEST_BOUNDED_H

#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sw_test.h"

/* What a bounded child reports. */
typedef struct sw_test_child {
    int  rc;                /* the function's return value */
    char msg[2048];         /* what it wrote there (an sw_error message) */
} sw_test_child;

/* Runs fn(arg, out) in a child; fails the test if the child is still running
 * after timeout_s (it is killed) or dies of a signal. Returns the function's
 * return value; *out (may be NULL) gets the child's report. */
static inline int sw_test_bounded(int (*fn)(void *arg, sw_test_child *out), void *arg,
                                  double timeout_s, sw_test_child *out)
{
    sw_test_child *shm = mmap(NULL, sizeof *shm, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
                              -1, 0);
    assert_true(shm != MAP_FAILED);
    memset(shm, 0, sizeof *shm);
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        shm->rc = fn(arg, shm);
        _exit(0);
    }
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int status = 0, hung = 0;
    for (;;) {
        pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid)
            break;
        clock_gettime(CLOCK_MONOTONIC, &t);
        if ((double)(t.tv_sec - t0.tv_sec) + (t.tv_nsec - t0.tv_nsec) / 1e9 > timeout_s) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            hung = 1;
            break;
        }
        struct timespec nap = { 0, 5 * 1000 * 1000 };
        nanosleep(&nap, NULL);
    }
    sw_test_child copy = *shm;
    munmap(shm, sizeof *shm);
    if (out)
        *out = copy;
    if (hung)
        fail_msg("still running after %.0f s (killed): a hang", timeout_s);
    if (WIFSIGNALED(status))
        fail_msg("the child died of signal %d", WTERMSIG(status));
    return copy.rc;
}

/* In a bounded child: later writes past `bytes` in any file fail with EFBIG
 * (SIGXFSZ ignored, as a program that checks its writes would see them). */
static inline void sw_test_limit_file_size(rlim_t bytes)
{
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit rl = { bytes, bytes };
    if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
        _exit(99);
}

typedef struct sw_test_fullfs {
    char dir[128];
    int  mounted;
} sw_test_fullfs;

/* Mounts a `size`-byte tmpfs on a new temporary directory and fills it
 * until `leave_free` bytes (rounded to tmpfs pages) are free. Returns 0, or
 * -1 with the reason in why (no root, no mount namespaces, ...). */
static inline int sw_test_fullfs_mount(sw_test_fullfs *fs, size_t size, size_t leave_free, char *why,
                                       size_t nwhy)
{
    memset(fs, 0, sizeof *fs);
    if (geteuid() != 0) {
        snprintf(why, nwhy, "mounting a small tmpfs needs root");
        return -1;
    }
    /* A private mount namespace (a new one each time is harmless): our
     * tmpfs vanishes with the process, whatever happens to it. */
    if (unshare(CLONE_NEWNS) != 0 || mount(NULL, "/", NULL, MS_REC | MS_PRIVATE, NULL) != 0) {
        snprintf(why, nwhy, "cannot make a private mount namespace: %s", strerror(errno));
        return -1;
    }
    snprintf(fs->dir, sizeof fs->dir, "/tmp/sw-fullfs-XXXXXX");
    if (!mkdtemp(fs->dir)) {
        snprintf(why, nwhy, "mkdtemp: %s", strerror(errno));
        return -1;
    }
    char opt[64];
    snprintf(opt, sizeof opt, "size=%zu,mode=0777", size);
    if (mount("tmpfs", fs->dir, "tmpfs", 0, opt) != 0) {
        snprintf(why, nwhy, "cannot mount a tmpfs: %s", strerror(errno));
        rmdir(fs->dir);
        return -1;
    }
    fs->mounted = 1;
    char fill[200];
    snprintf(fill, sizeof fill, "%s/fill", fs->dir);
    int fd = open(fill, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(fd >= 0);
    static const char zeros[4096];
    size_t room = size > leave_free ? size - leave_free : 0;
    for (size_t done = 0; done < room;) {
        ssize_t w = write(fd, zeros, room - done < sizeof zeros ? room - done : sizeof zeros);
        if (w <= 0)
            break;
        done += (size_t)w;
    }
    close(fd);
    return 0;
}

/* Files in fs->dir besides the filler (what a failed write left behind). */
static inline int sw_test_fullfs_leftovers(const sw_test_fullfs *fs, char *names, size_t n)
{
    char cmd[300];
    snprintf(cmd, sizeof cmd, "ls -A '%s' | grep -v '^fill$'", fs->dir);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t got = fread(names, 1, n - 1, p);
    names[got] = '\0';
    pclose(p);
    return got > 0;
}

static inline void sw_test_fullfs_umount(sw_test_fullfs *fs)
{
    if (fs->mounted && umount2(fs->dir, MNT_DETACH) == 0)
        fs->mounted = 0;
    if (fs->dir[0])
        rmdir(fs->dir);
    fs->dir[0] = '\0';
}

#endif
