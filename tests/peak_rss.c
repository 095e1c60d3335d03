/* SPDX-License-Identifier: Apache-2.0 */
/* cpc_peak_rss FILE PROGRAM [ARGS...]: runs PROGRAM, writes its peak resident memory in bytes
 * to FILE, and exits with its exit status (128 + the signal that ended it).
 *
 * A test process cannot measure a program it starts itself: on Linux a process's peak resident
 * memory (ru_maxrss) keeps that of the memory it replaced at exec, so a child the test spawns
 * (posix_spawn) reports at least the test process's own peak, and a forked one its size at the
 * fork.  Forked from this small program instead, the child starts from this program's size,
 * far below any run's peak. */
#define _GNU_SOURCE
#include <stdio.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

int main(int argc, char** argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: cpc_peak_rss FILE PROGRAM [ARGS...]\n");
        return 2;
    }
    const pid_t pid = fork();
    if (pid < 0) {
        perror("cpc_peak_rss: fork");
        return 2;
    }
    if (pid == 0) {
        execvp(argv[2], argv + 2);
        perror("cpc_peak_rss: exec");
        _exit(127);
    }
    int status = 0;
    struct rusage usage;
    if (wait4(pid, &status, 0, &usage) != pid) {
        perror("cpc_peak_rss: wait4");
        return 2;
    }
    FILE* out = fopen(argv[1], "w");
    if (!out || fprintf(out, "%lld\n", (long long)usage.ru_maxrss * 1024) < 0 || fclose(out) != 0) {
        perror("cpc_peak_rss: writing the peak");
        return 2;
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
