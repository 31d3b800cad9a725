/* test_watch.c - the file watcher alone, against the ways editors save: an
 * in-place write, a temporary renamed over, vim's backup rename and 4913
 * probe, sed -i, bursts of saves collated, delete and recreate, droppings
 * and other names ignored, files in two directories, the set replaced,
 * spellings of one path, waking, and out of memory leaving the set as it was. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "pipeline/watch.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* Long enough for any event to arrive on a loaded machine; a wait that
 * succeeds returns as soon as the batch is due. */
#define WAIT_MS 3000
/* How long "nothing more comes" is looked for. */
#define QUIET_MS 200

static char tmpdir[64];

static const char *at(const char *name)
{
    static char buf[4][256];
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", tmpdir, name);
    return buf[k];
}

static void write_file(const char *name, const char *text)
{
    FILE *f = fopen(at(name), "w");
    if (!f || fputs(text, f) < 0 || fclose(f))
        fail_msg("cannot write %s", at(name));
}

static void read_file(const char *name, char *buf, size_t size)
{
    FILE *f = fopen(at(name), "r");
    if (!f)
        fail_msg("cannot read %s", at(name));
    size_t n = fread(buf, 1, size - 1, f);
    buf[n] = 0;
    fclose(f);
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000};
    nanosleep(&ts, NULL);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/kiri_test_watch_XXXXXX");
    if (!mkdtemp(tmpdir))
        return -1;
    if (mkdir(at("d1"), 0755) || mkdir(at("d2"), 0755))
        return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

/* A watcher over the given names (under tmpdir), each file written first. */
static watch *watch_on(const char *const *names, size_t n)
{
    kiri_error err;
    watch *w = watch_new(&err);
    if (!w)
        fail_msg("watch_new: %s", err.message);
    char paths[8][256];
    const char *pp[8];
    assert_true(n <= 8);
    for (size_t i = 0; i < n; i++) {
        write_file(names[i], "<svg/>\n");
        snprintf(paths[i], sizeof paths[i], "%s", at(names[i]));
        pp[i] = paths[i];
    }
    if (watch_set_files(w, pp, n, &err))
        fail_msg("watch_set_files: %s", err.message);
    assert_int_equal(watch_nfiles(w), n);
    return w;
}

/* One batch: the changed and gone files' names (after tmpdir/), each list
 * joined by spaces. Fails on a timeout. */
static void expect_batch(watch *w, const char *want_changed, const char *want_gone)
{
    const char *const *ch, *const *gn;
    size_t nch, ngn;
    kiri_error err;
    int st = watch_wait(w, 50, WAIT_MS, &ch, &nch, &gn, &ngn, &err);
    if (st != WATCH_CHANGED)
        fail_msg("watch_wait gave %d (%s), expected a batch", st, st < 0 ? err.message : "");
    char got[2][512] = {"", ""};
    size_t skip = strlen(tmpdir) + 1;
    for (size_t i = 0; i < nch; i++)
        snprintf(got[0] + strlen(got[0]), sizeof got[0] - strlen(got[0]), "%s%s", i ? " " : "",
                 strlen(ch[i]) > skip ? ch[i] + skip : ch[i]);
    for (size_t i = 0; i < ngn; i++)
        snprintf(got[1] + strlen(got[1]), sizeof got[1] - strlen(got[1]), "%s%s", i ? " " : "",
                 strlen(gn[i]) > skip ? gn[i] + skip : gn[i]);
    assert_string_equal(got[0], want_changed);
    assert_string_equal(got[1], want_gone);
}

static void expect_quiet(watch *w)
{
    const char *const *ch;
    size_t nch = 99;
    int st = watch_wait(w, 50, QUIET_MS, &ch, &nch, NULL, NULL, NULL);
    if (st != WATCH_TIMEOUT)
        fail_msg("expected nothing, got %d with %zu changed (first %s)", st, nch,
                 nch && st == WATCH_CHANGED ? ch[0] : "-");
    assert_int_equal(nch, 0);
    assert_null(ch);
}

static void test_in_place_write(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    expect_quiet(w); /* writing before watch_set_files is not a change */
    write_file("d1/a.svg", "<svg>1</svg>\n");
    expect_batch(w, "d1/a.svg", "");
    expect_quiet(w); /* one save, one batch */
    watch_free(&w);
    assert_null(w);
    watch_free(&w);
    watch_free(NULL);
}

static void test_temp_renamed_over(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    write_file("d1/.a.svg.tmp123", "<svg>2</svg>\n");
    assert_int_equal(rename(at("d1/.a.svg.tmp123"), at("d1/a.svg")), 0);
    expect_batch(w, "d1/a.svg", "");
    expect_quiet(w);
    watch_free(&w);
}

static void test_sed_in_place(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "sed -i 's/svg/svg id=\"x\"/' '%s'", at("d1/a.svg"));
    assert_int_equal(system(cmd), 0);
    expect_batch(w, "d1/a.svg", "");
    expect_quiet(w);
    char buf[64];
    read_file("d1/a.svg", buf, sizeof buf);
    assert_string_equal(buf, "<svg id=\"x\"/>\n");
    watch_free(&w);
}

/* What vim does on :w with its defaults on Linux: probe the directory with a
 * file named 4913, rename the file to its backup, write the file anew,
 * delete the backup; the swap file comes and goes beside it. */
static void test_vim_like_save(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    write_file("d1/.a.svg.swp", "swap");
    write_file("d1/4913", "");
    assert_int_equal(unlink(at("d1/4913")), 0);
    assert_int_equal(rename(at("d1/a.svg"), at("d1/a.svg~")), 0);
    write_file("d1/a.svg", "<svg>vim</svg>\n");
    assert_int_equal(unlink(at("d1/a.svg~")), 0);
    assert_int_equal(unlink(at("d1/.a.svg.swp")), 0);
    /* the rename away is not reported as gone: the file is back when the burst ends */
    expect_batch(w, "d1/a.svg", "");
    expect_quiet(w);
    watch_free(&w);
}

struct burst {
    int saves, gap_ms;
    double last_write_ms;
};

static void *burst_writer(void *data)
{
    struct burst *b = data;
    for (int i = 0; i < b->saves; i++) {
        char text[32], tmp[32];
        snprintf(text, sizeof text, "save %d\n", i);
        /* every other save renamed over, as editors alternate */
        if (i % 2) {
            snprintf(tmp, sizeof tmp, "d1/.tmp%d", i);
            write_file(tmp, text);
            if (rename(at(tmp), at("d1/a.svg")))
                return NULL;
        } else {
            write_file("d1/a.svg", text);
        }
        b->last_write_ms = now_ms();
        sleep_ms(b->gap_ms);
    }
    return NULL;
}

/* 50 saves within a second: a handful of batches, and the last one comes
 * after the last save, with the last content. */
static void test_burst_collated(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    struct burst b = {50, 15, 0};
    pthread_t th;
    double start = now_ms();
    assert_int_equal(pthread_create(&th, NULL, burst_writer, &b), 0);
    int batches = 0;
    double last_batch = 0;
    for (;;) {
        const char *const *ch;
        size_t nch;
        kiri_error err;
        int st = watch_wait(w, 50, 1000, &ch, &nch, NULL, NULL, &err);
        assert_true(st >= 0);
        if (st == WATCH_TIMEOUT)
            break;
        assert_int_equal(st, WATCH_CHANGED);
        assert_int_equal(nch, 1);
        batches++;
        last_batch = now_ms();
    }
    assert_int_equal(pthread_join(th, NULL), 0);
    double took = b.last_write_ms - start;
    char buf[64];
    read_file("d1/a.svg", buf, sizeof buf);
    assert_string_equal(buf, "save 49\n");
    print_message("    50 saves in %.0f ms gave %d batches\n", took, batches);
    assert_true(took < 1500); /* the saves did come within about a second */
    assert_true(batches >= 1);
    assert_true(batches <= 10);
    /* the last batch reports the last save: it came after it, debounced */
    assert_true(last_batch >= b.last_write_ms + 45);
    watch_free(&w);
}

static void test_delete_and_recreate(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg", "d1/b.svg"};
    watch *w = watch_on(names, 2);
    assert_int_equal(unlink(at("d1/a.svg")), 0);
    expect_batch(w, "", "d1/a.svg");
    expect_quiet(w);
    write_file("d1/a.svg", "<svg>back</svg>\n");
    expect_batch(w, "d1/a.svg", "");
    /* moved away is gone too; moved back in is a change */
    assert_int_equal(rename(at("d1/b.svg"), at("d2/b.svg")), 0);
    expect_batch(w, "", "d1/b.svg");
    assert_int_equal(rename(at("d2/b.svg"), at("d1/b.svg")), 0);
    expect_batch(w, "d1/b.svg", "");
    /* a gone file and a changed one in one burst: one batch with both */
    assert_int_equal(unlink(at("d1/b.svg")), 0);
    write_file("d1/a.svg", "<svg>again</svg>\n");
    expect_batch(w, "d1/a.svg", "d1/b.svg");
    watch_free(&w);
}

/* The directory itself removed and made again: its files are gone, then
 * picked up once it is back (looked for while waiting). */
static void test_directory_recreated(void **state)
{
    (void)state;
    assert_int_equal(mkdir(at("d3"), 0755), 0);
    const char *names[] = {"d3/c.svg"};
    watch *w = watch_on(names, 1);
    assert_int_equal(unlink(at("d3/c.svg")), 0);
    assert_int_equal(rmdir(at("d3")), 0);
    const char *const *ch, *const *gn;
    size_t nch, ngn;
    /* one batch or two (the name, then the directory): c.svg only ever gone */
    int st = watch_wait(w, 50, WAIT_MS, &ch, &nch, &gn, &ngn, NULL);
    assert_int_equal(st, WATCH_CHANGED);
    assert_int_equal(nch, 0);
    assert_int_equal(ngn, 1);
    st = watch_wait(w, 50, QUIET_MS, &ch, &nch, &gn, &ngn, NULL);
    if (st == WATCH_CHANGED)
        assert_true(nch == 0 && ngn == 1);
    assert_int_equal(mkdir(at("d3"), 0755), 0);
    write_file("d3/c.svg", "<svg/>\n");
    expect_batch(w, "d3/c.svg", "");
    watch_free(&w);
}

static void test_droppings_and_other_names_ignored(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    const char *drops[] = {"d1/a.svg~", "d1/.a.svg.swp", "d1/.a.svg.swx", "d1/4913",
                           "d1/#a.svg#", "d1/.#a.svg", "d1/b.svg", "d1/a.svg.bak", "d2/a.svg"};
    for (size_t i = 0; i < sizeof drops / sizeof drops[0]; i++) {
        write_file(drops[i], "x");
        assert_int_equal(unlink(at(drops[i])), 0);
    }
    expect_quiet(w);
    assert_true(watch_is_dropping("a.svg~"));
    assert_true(watch_is_dropping(".a.svg.swp"));
    assert_true(watch_is_dropping(".a.svg.swx"));
    assert_true(watch_is_dropping("4913"));
    assert_true(watch_is_dropping("#a.svg#"));
    assert_false(watch_is_dropping("a.svg"));
    assert_false(watch_is_dropping("49130"));
    assert_false(watch_is_dropping("a.swp")); /* vim's swap files start with a dot */
    assert_false(watch_is_dropping("#"));
    /* a dropping's name is never watched */
    kiri_error err;
    const char *bad[] = {at("d1/4913")};
    assert_int_equal(watch_set_files(w, bad, 1, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.file, at("d1/4913"));
    assert_int_equal(watch_nfiles(w), 1); /* the set as it was */
    const char *dir[] = {at("d1/")};
    assert_int_equal(watch_set_files(w, dir, 1, &err), KIRI_ERR_INVALID);
    write_file("d1/a.svg", "still watched");
    expect_batch(w, "d1/a.svg", "");
    watch_free(&w);
}

static void test_two_directories(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg", "d2/b.svg", "d2/c.obj"};
    watch *w = watch_on(names, 3);
    write_file("d2/c.obj", "v 0 0 0\n");
    write_file("d1/a.svg", "<svg>1</svg>\n");
    expect_batch(w, "d1/a.svg d2/c.obj", ""); /* in the set's order */
    write_file("d2/b.svg", "<svg>2</svg>\n");
    expect_batch(w, "d2/b.svg", "");
    expect_quiet(w);
    watch_free(&w);
}

static void test_set_replaced(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    kiri_error err;
    write_file("d2/b.svg", "<svg/>");
    const char *next[] = {at("d2/b.svg")};
    assert_int_equal(watch_set_files(w, next, 1, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_int_equal(watch_nfiles(w), 1);
    assert_string_equal(watch_file_at(w, 0), at("d2/b.svg"));
    assert_null(watch_file_at(w, 1));
    write_file("d1/a.svg", "<svg>not watched now</svg>");
    expect_quiet(w);
    write_file("d2/b.svg", "<svg>watched</svg>");
    expect_batch(w, "d2/b.svg", "");
    /* an event not yet reported survives a set that keeps its file */
    write_file("d2/b.svg", "<svg>pending</svg>");
    assert_int_equal(watch_pending(w, &err), 1);
    const char *both[] = {at("d1/a.svg"), at("d2/b.svg")};
    assert_int_equal(watch_set_files(w, both, 2, &err), KIRI_OK);
    expect_batch(w, "d2/b.svg", "");
    /* the empty set: nothing reported */
    assert_int_equal(watch_set_files(w, NULL, 0, &err), KIRI_OK);
    assert_int_equal(watch_nfiles(w), 0);
    write_file("d2/b.svg", "<svg/>");
    expect_quiet(w);
    /* a missing directory: an error naming the file, the set as it was */
    assert_int_equal(watch_set_files(w, both, 2, &err), KIRI_OK);
    const char *missing[] = {at("d1/a.svg"), at("nowhere/x.svg")};
    assert_int_equal(watch_set_files(w, missing, 2, &err), KIRI_ERR_IO);
    assert_string_equal(err.file, at("nowhere/x.svg"));
    assert_non_null(strstr(err.message, "cannot watch its directory"));
    assert_int_equal(watch_nfiles(w), 2);
    write_file("d1/a.svg", "<svg>x</svg>");
    expect_batch(w, "d1/a.svg", "");
    watch_free(&w);
}

/* "d1/../d1/a.svg", "./d1/a.svg" and the plain path are one file, reported
 * by the spelling given; a relative path resolves against the working directory. */
static void test_spellings(void **state)
{
    (void)state;
    write_file("d1/a.svg", "<svg/>");
    char cwd[512];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(tmpdir), 0);
    kiri_error err;
    watch *w = watch_new(&err);
    assert_non_null(w);
    const char *paths[] = {"d2/../d1/a.svg", "./d1/a.svg", "d1/a.svg"};
    assert_int_equal(watch_set_files(w, paths, 3, &err), KIRI_OK);
    assert_int_equal(watch_nfiles(w), 1);
    assert_string_equal(watch_file_at(w, 0), "d2/../d1/a.svg");
    write_file("d1/a.svg", "<svg>1</svg>");
    const char *const *ch;
    size_t nch;
    assert_int_equal(watch_wait(w, 50, WAIT_MS, &ch, &nch, NULL, NULL, &err), WATCH_CHANGED);
    assert_int_equal(nch, 1);
    assert_string_equal(ch[0], "d2/../d1/a.svg");
    /* a file in the working directory itself */
    const char *here[] = {"top.svg"};
    assert_int_equal(watch_set_files(w, here, 1, &err), KIRI_OK);
    write_file("top.svg", "<svg/>");
    assert_int_equal(watch_wait(w, 50, WAIT_MS, &ch, &nch, NULL, NULL, &err), WATCH_CHANGED);
    assert_string_equal(ch[0], "top.svg");
    assert_int_equal(chdir(cwd), 0);
    watch_free(&w);
}

static void *waker(void *data)
{
    sleep_ms(100);
    watch_wake(data);
    return NULL;
}

static void test_wake_and_poll(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    /* a wake before the wait is kept: the wait returns at once */
    watch_wake(w);
    watch_wake(NULL);
    double t0 = now_ms();
    assert_int_equal(watch_wait(w, 50, -1, NULL, NULL, NULL, NULL, NULL), WATCH_WOKEN);
    assert_true(now_ms() - t0 < 1000);
    /* from another thread, while waiting without a timeout */
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, waker, w), 0);
    assert_int_equal(watch_wait(w, 50, -1, NULL, NULL, NULL, NULL, NULL), WATCH_WOKEN);
    assert_int_equal(pthread_join(th, NULL), 0);
    /* the front end's way: poll watch_fd, sleep watch_due_ms, wait with timeout 0 */
    assert_true(watch_fd(w) >= 0);
    assert_int_equal(watch_due_ms(w, 50), -1);
    assert_int_equal(watch_wait(w, 50, 0, NULL, NULL, NULL, NULL, NULL), WATCH_TIMEOUT);
    write_file("d1/a.svg", "<svg>p</svg>");
    assert_int_equal(watch_pending(w, NULL), 1);
    int due = watch_due_ms(w, 50);
    assert_true(due >= 0 && due <= 50);
    sleep_ms(due + 5);
    assert_int_equal(watch_due_ms(w, 50), 0);
    const char *const *ch;
    size_t nch;
    assert_int_equal(watch_wait(w, 50, 0, &ch, &nch, NULL, NULL, NULL), WATCH_CHANGED);
    assert_int_equal(nch, 1);
    assert_int_equal(watch_pending(w, NULL), 0);
    /* debounce 0: reported as soon as seen */
    write_file("d1/a.svg", "<svg>q</svg>");
    t0 = now_ms();
    assert_int_equal(watch_wait(w, 0, WAIT_MS, &ch, &nch, NULL, NULL, NULL), WATCH_CHANGED);
    watch_free(&w);
}

/* Every allocation of watch_new and watch_set_files failing in turn: out of
 * memory, the watcher as it was and still working. */
static void test_out_of_memory(void **state)
{
    (void)state;
    const char *names[] = {"d1/a.svg"};
    watch *w = watch_on(names, 1);
    const char *next[] = {at("d1/a.svg"), at("d2/b.svg"), at("d2/c.svg")};
    int st = -1;
    long k;
    for (k = 0; k < 100 && st != KIRI_OK; k++) {
        kiri_error err;
        kiri_alloc_fail_after(k);
        st = watch_set_files(w, next, 3, &err);
        kiri_alloc_fail_after(-1);
        if (st != KIRI_OK) {
            assert_int_equal(st, KIRI_ERR_NOMEM);
            assert_int_equal(watch_nfiles(w), 1);
        }
    }
    assert_int_equal(st, KIRI_OK);
    assert_true(k > 3);
    assert_int_equal(watch_nfiles(w), 3);
    write_file("d2/c.svg", "<svg/>");
    expect_batch(w, "d2/c.svg", "");
    for (k = 0; k < 10; k++) {
        kiri_alloc_fail_after(k);
        watch *v = watch_new(NULL);
        kiri_alloc_fail_after(-1);
        if (v) {
            watch_free(&v);
            break;
        }
    }
    assert_true(k >= 1);
    watch_free(&w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_in_place_write),
        cmocka_unit_test(test_temp_renamed_over),
        cmocka_unit_test(test_sed_in_place),
        cmocka_unit_test(test_vim_like_save),
        cmocka_unit_test(test_burst_collated),
        cmocka_unit_test(test_delete_and_recreate),
        cmocka_unit_test(test_directory_recreated),
        cmocka_unit_test(test_droppings_and_other_names_ignored),
        cmocka_unit_test(test_two_directories),
        cmocka_unit_test(test_set_replaced),
        cmocka_unit_test(test_spellings),
        cmocka_unit_test(test_wake_and_poll),
        cmocka_unit_test(test_out_of_memory),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
