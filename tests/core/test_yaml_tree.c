/* test_yaml_tree.c — core/yaml_tree.c: marked trees, malformed input,
 * duplicate keys, typed scalars with units, key checking with hints,
 * --set overrides. */
#include <math.h>

#include "test_util.h"
#include "yaml_tree.h"

static cdm_ynode *parse(const char *text, cdm_err *err)
{
    memset(err, 0, sizeof *err);
    return cdm_yaml_load_string(text, "t.yaml", err);
}

static cdm_ynode *parse_ok(const char *text)
{
    cdm_err err;
    cdm_ynode *n = parse(text, &err);
    ck_assert_msg(n != NULL, "parse failed: %s", err.msg);
    ck_assert_int_eq(err.status, 0);
    return n;
}

/* Refused with EINVAL and a message starting "t.yaml:line:col: ". */
static void parse_refused(const char *text, int line, int col, const char *needle)
{
    cdm_err err;
    cdm_ynode *n = parse(text, &err);
    ck_assert_msg(n == NULL, "accepted: %s", text);
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    tu_assert_at(err.msg, "t.yaml", line, col);
    tu_assert_has(err.msg, needle);
}

/* ---- parsing ------------------------------------------------------------ */

START_TEST(parse_marks)
{
    cdm_ynode *r = parse_ok("a: 1\n"
                            "b:\n"
                            "  c: [x, 'y']\n"
                            "  d: {e: \"q\"}\n");
    ck_assert_int_eq(r->kind, CDM_YMAP);
    ck_assert_uint_eq(r->n, 2);
    cdm_ynode *a = cdm_ymap_get(r, "a");
    ck_assert_ptr_nonnull(a);
    ck_assert_int_eq(a->kind, CDM_YSCALAR);
    ck_assert_str_eq(a->value, "1");
    ck_assert_str_eq(a->key, "a");
    ck_assert_int_eq(a->quoted, 0);
    ck_assert_str_eq(a->mark.file, "t.yaml");
    ck_assert_int_eq(a->mark.line, 1);
    ck_assert_int_eq(a->mark.col, 4);
    ck_assert_int_eq(a->key_mark.line, 1);
    ck_assert_int_eq(a->key_mark.col, 1);
    cdm_ynode *b = cdm_ymap_get(r, "b");
    ck_assert_int_eq(b->kind, CDM_YMAP);
    ck_assert_int_eq(b->key_mark.line, 2);
    cdm_ynode *c = cdm_ymap_get(b, "c");
    ck_assert_int_eq(c->kind, CDM_YSEQ);
    ck_assert_uint_eq(c->n, 2);
    ck_assert_str_eq(c->items[0]->value, "x");
    ck_assert_int_eq(c->items[0]->quoted, 0);
    ck_assert_int_eq(c->items[0]->mark.line, 3);
    ck_assert_int_eq(c->items[0]->mark.col, 7);
    ck_assert_str_eq(c->items[1]->value, "y");
    ck_assert_int_eq(c->items[1]->quoted, 1);
    ck_assert_int_eq(c->items[1]->mark.col, 10);
    cdm_ynode *e = cdm_ymap_get(cdm_ymap_get(b, "d"), "e");
    ck_assert_str_eq(e->value, "q");
    ck_assert_int_eq(e->quoted, 1);
    ck_assert_int_eq(e->mark.line, 4);
    ck_assert_int_eq(e->mark.col, 10);
    ck_assert_ptr_null(cdm_ymap_get(r, "z"));
    ck_assert_ptr_null(cdm_ymap_get(a, "a")); /* not a map */

    /* Deep copy: equal, but no shared storage. */
    cdm_ynode *k = cdm_ynode_clone(r);
    ck_assert_ptr_nonnull(k);
    ck_assert_ptr_ne(k, r);
    cdm_ynode *kc = cdm_ymap_get(cdm_ymap_get(k, "b"), "c");
    ck_assert_ptr_ne(kc, c);
    ck_assert_str_eq(kc->items[1]->value, "y");
    ck_assert_int_eq(kc->items[1]->quoted, 1);
    ck_assert_int_eq(kc->items[1]->mark.col, 10);
    ck_assert_ptr_ne(kc->items[1]->value, c->items[1]->value);
    cdm_ynode_free(r);
    ck_assert_str_eq(cdm_ymap_get(k, "a")->value, "1"); /* survives the original */
    cdm_ynode_free(k);
}
END_TEST

START_TEST(parse_malformed)
{
    parse_refused("a: 1\n b: 2\n", 2, 3, "malformed YAML: mapping values are not allowed");
    parse_refused("a:\n  - 1\n  b: 2\n", 3, 3, "malformed YAML");
    parse_refused("a: \"unterminated\n", 2, 1, "quoted scalar");
    parse_refused("a: [1, 2\nb: 3\n", 2, 2, "check indentation, colons and brackets");
}
END_TEST

START_TEST(parse_duplicate_keys)
{
    parse_refused("a: 1\nb: 2\na: 3\n", 3, 1, "duplicate key 'a'");
    parse_refused("top:\n  x: 1\n  y: {x: 1, x: 2}\n", 3, 13, "duplicate key 'x'");
    /* The same key in different mappings is fine. */
    cdm_ynode *r = parse_ok("a: {x: 1}\nb: {x: 2}\n");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(parse_empty_and_multi)
{
    cdm_err err;
    ck_assert_ptr_null(parse("", &err));
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml: the file is empty; it must hold a YAML mapping");
    ck_assert_ptr_null(parse("a: 1\n---\nb: 2\n", &err));
    tu_assert_has(err.msg, "more than one YAML document");
    /* A document end marker alone is not a second document. */
    cdm_ynode *r = parse_ok("a: 1\n...\n");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(parse_file)
{
    const char *path = tu_write("f.yaml", "k: v\n");
    cdm_err err = {0};
    cdm_ynode *r = cdm_yaml_load_file(path, &err);
    ck_assert_ptr_nonnull(r);
    ck_assert_str_eq(cdm_ymap_get(r, "k")->mark.file, path);
    cdm_ynode_free(r);

    memset(&err, 0, sizeof err);
    ck_assert_ptr_null(cdm_yaml_load_file(tu_path("missing.yaml"), &err));
    ck_assert_int_eq(err.status, CARDEM_ENOTFOUND);
    tu_assert_has(err.msg, "missing.yaml: cannot open");

    /* A file larger than the first read buffer comes back whole. */
    size_t big = 20000;
    char *text = malloc(big + 16);
    memcpy(text, "k: ", 3);
    memset(text + 3, 'x', big);
    strcpy(text + 3 + big, "\n");
    path = tu_write("big.yaml", text);
    size_t len = 0;
    memset(&err, 0, sizeof err);
    char *back = cdm_read_text_file(path, &len, &err);
    ck_assert_ptr_nonnull(back);
    ck_assert_uint_eq(len, big + 4);
    ck_assert_str_eq(back, text);
    free(back);
    free(text);
}
END_TEST

/* ---- typed scalars ------------------------------------------------------ */

static cdm_ynode *scalar(const char *yaml_value)
{
    char text[256];
    snprintf(text, sizeof text, "v: %s\n", yaml_value);
    return parse_ok(text);
}

START_TEST(scalar_double_units)
{
    cdm_err err = {0};
    double v = -1;
    cdm_ynode *r = scalar("0.02 ms");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "time.dt_ms", "ms", &v, &err), 0);
    ck_assert_double_eq(v, 0.02);
    cdm_ynode_free(r);

    r = scalar("0.02ms"); /* no space is fine too */
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "time.dt_ms", "ms", &v, &err), 0);
    ck_assert_double_eq(v, 0.02);
    cdm_ynode_free(r);

    r = scalar("-1.5e-3");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "x", NULL, &v, &err), 0);
    ck_assert_double_eq(v, -1.5e-3);
    cdm_ynode_free(r);

    /* Wrong unit: the message names the right one. */
    v = 7;
    r = scalar("0.02 s");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "time.dt_ms", "ms", &v, &err), CARDEM_EINVAL);
    ck_assert_double_eq(v, 7); /* untouched */
    ck_assert_str_eq(err.msg, "t.yaml:1:4: wrong unit 's' for time.dt_ms: it is in ms; convert the value to ms");
    cdm_ynode_free(r);

    /* A unit where none is allowed. */
    memset(&err, 0, sizeof err);
    r = scalar("3 mV");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "g", NULL, &v, &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "g must be a plain number, not '3 mV'");
    cdm_ynode_free(r);

    /* Quoted "1" is a string, not a number. */
    memset(&err, 0, sizeof err);
    r = scalar("\"1\"");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "n", NULL, &v, &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:1:4: n must be a number, not '1'");
    cdm_ynode_free(r);

    /* Not numbers, or not finite. */
    static const char *const bad[] = {"abc", "nan", "inf", "1e999", "''"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&err, 0, sizeof err);
        r = scalar(bad[i]);
        ck_assert_msg(cdm_yscalar_double(cdm_ymap_get(r, "v"), "x", "ms", &v, &err) == CARDEM_EINVAL, "accepted %s",
                      bad[i]);
        tu_assert_at(err.msg, "t.yaml", 1, 4);
        cdm_ynode_free(r);
    }

    /* A mapping is not a number. */
    memset(&err, 0, sizeof err);
    r = scalar("{a: 1}");
    ck_assert_int_eq(cdm_yscalar_double(cdm_ymap_get(r, "v"), "x", NULL, &v, &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:1:4: x must be a single value, not a mapping (key: value)");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(scalar_long)
{
    cdm_err err = {0};
    long v = 0;
    cdm_ynode *r = scalar("-42");
    ck_assert_int_eq(cdm_yscalar_long(cdm_ymap_get(r, "v"), "n", &v, &err), 0);
    ck_assert_int_eq(v, -42);
    cdm_ynode_free(r);
    static const char *const bad[] = {"1.5", "'3'", "3 cells", "x", "99999999999999999999999"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&err, 0, sizeof err);
        v = 5;
        r = scalar(bad[i]);
        ck_assert_msg(cdm_yscalar_long(cdm_ymap_get(r, "v"), "n", &v, &err) == CARDEM_EINVAL, "accepted %s", bad[i]);
        ck_assert_int_eq(v, 5);
        tu_assert_has(err.msg, "n must be a whole number");
        cdm_ynode_free(r);
    }
}
END_TEST

START_TEST(scalar_bool_and_string)
{
    static const char *const yes[] = {"true", "True", "yes", "YES", "on"};
    static const char *const no[] = {"false", "FALSE", "no", "No", "off"};
    cdm_err err = {0};
    int b;
    for (size_t i = 0; i < 5; i++) {
        cdm_ynode *r = scalar(yes[i]);
        b = -1;
        ck_assert_int_eq(cdm_yscalar_bool(cdm_ymap_get(r, "v"), "f", &b, &err), 0);
        ck_assert_msg(b == 1, "%s gave %d", yes[i], b);
        cdm_ynode_free(r);
        r = scalar(no[i]);
        b = -1;
        ck_assert_int_eq(cdm_yscalar_bool(cdm_ymap_get(r, "v"), "f", &b, &err), 0);
        ck_assert_msg(b == 0, "%s gave %d", no[i], b);
        cdm_ynode_free(r);
    }
    static const char *const bad[] = {"1", "0", "maybe", "y"};
    for (size_t i = 0; i < 4; i++) {
        memset(&err, 0, sizeof err);
        cdm_ynode *r = scalar(bad[i]);
        ck_assert_msg(cdm_yscalar_bool(cdm_ymap_get(r, "v"), "f", &b, &err) == CARDEM_EINVAL, "accepted %s", bad[i]);
        tu_assert_has(err.msg, "f must be true or false");
        cdm_ynode_free(r);
    }
    /* A quoted "yes" is a string, as a quoted "1" is not a number. */
    memset(&err, 0, sizeof err);
    cdm_ynode *q = scalar("\"yes\"");
    ck_assert_int_eq(cdm_yscalar_bool(cdm_ymap_get(q, "v"), "f", &b, &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "f must be true or false without quotes");
    cdm_ynode_free(q);
    memset(&err, 0, sizeof err);
    cdm_ynode *r = scalar("hello world");
    const char *s = NULL;
    ck_assert_int_eq(cdm_yscalar_string(cdm_ymap_get(r, "v"), "s", &s, &err), 0);
    ck_assert_str_eq(s, "hello world");
    cdm_ynode_free(r);
    memset(&err, 0, sizeof err);
    r = scalar("[a, b]");
    ck_assert_int_eq(cdm_yscalar_string(cdm_ymap_get(r, "v"), "s", &s, &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:1:4: s must be a single value, not a list");
    cdm_ynode_free(r);
}
END_TEST

/* ---- key checking ------------------------------------------------------- */

START_TEST(check_keys_hints)
{
    static const char *const keys[] = {"duration_ms", "dt_ms"};
    cdm_err err = {0};
    cdm_ynode *r = parse_ok("time:\n  duration_ms: 1\n  dt_ms: 0.1\n");
    ck_assert_int_eq(cdm_ymap_check_keys(cdm_ymap_get(r, "time"), keys, 2, "time", &err), 0);
    cdm_ynode_free(r);

    r = parse_ok("time:\n  duration_ms: 1\n  durration_ms: 0.1\n");
    ck_assert_int_eq(cdm_ymap_check_keys(cdm_ymap_get(r, "time"), keys, 2, "time", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:3:3: unknown key 'durration_ms' in time; did you mean 'duration_ms'?");
    cdm_ynode_free(r);

    memset(&err, 0, sizeof err);
    r = parse_ok("time: {zzzzzzz: 1}\n");
    ck_assert_int_eq(cdm_ymap_check_keys(cdm_ymap_get(r, "time"), keys, 2, "time", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:1:8: unknown key 'zzzzzzz' in time; valid keys: duration_ms, dt_ms");
    cdm_ynode_free(r);

    memset(&err, 0, sizeof err);
    r = parse_ok("time: [1, 2]\n");
    ck_assert_int_eq(cdm_ymap_check_keys(cdm_ymap_get(r, "time"), keys, 2, "time", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "t.yaml:1:7: time must be a mapping (key: value), not a list");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(nearest_words)
{
    ck_assert_uint_eq(cdm_edit_distance("kitten", "sitting"), 3);
    ck_assert_uint_eq(cdm_edit_distance("", "abc"), 3);
    ck_assert_uint_eq(cdm_edit_distance("same", "same"), 0);
    static const char *const words[] = {"ionic", "coupling", "analysis"};
    ck_assert_str_eq(cdm_nearest("ionc", words, 3), "ionic");
    ck_assert_str_eq(cdm_nearest("analysys", words, 3), "analysis");
    ck_assert_str_eq(cdm_nearest("analy", words, 3), "analysis"); /* prefix, 3 edits */
    ck_assert_ptr_null(cdm_nearest("mechanics", words, 3));
    ck_assert_ptr_null(cdm_nearest("x", words, 0));
}
END_TEST

START_TEST(error_records)
{
    cdm_err err = {0};
    cdm_mark m = {"f.yaml", 3, 7};
    ck_assert_int_eq(cdm_err_at(&err, CARDEM_EINVAL, m, "bad %s", "thing"), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "f.yaml:3:7: bad thing");
    /* The first error wins. */
    ck_assert_int_eq(cdm_errf(&err, CARDEM_EIO, "second"), CARDEM_EIO);
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "f.yaml:3:7: bad thing");
    cdm_err e2 = {0};
    cdm_mark nol = {"g.yaml", 0, 0};
    cdm_err_at(&e2, CARDEM_EIO, nol, "whole file");
    ck_assert_str_eq(e2.msg, "g.yaml: whole file");
    ck_assert_int_eq(e2.status, CARDEM_EIO);
    ck_assert_int_eq(cdm_errf(NULL, CARDEM_ENOMEM, "no record"), CARDEM_ENOMEM);
    ck_assert_str_eq(cdm_strerror(CARDEM_OK), "success");
    ck_assert_str_eq(cdm_strerror(CARDEM_ELINK), "field link error");
    ck_assert_str_eq(cdm_strerror(-1000), "unknown status");
    ck_assert_ptr_eq(cdm_intern("abc"), cdm_intern("abc"));
    ck_assert_str_eq(cdm_intern("abc"), "abc");
}
END_TEST

/* ---- --set -------------------------------------------------------------- */

static const char *const set_doc = "tissue:\n"
                                   "  count: 4\n"
                                   "list: [a, b, c]\n"
                                   "scal: 1\n";

START_TEST(set_replace)
{
    cdm_ynode *r = parse_ok(set_doc);
    cdm_err err = {0};
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.count=16", &err), 0);
    cdm_ynode *c = cdm_ymap_get(cdm_ymap_get(r, "tissue"), "count");
    ck_assert_str_eq(c->value, "16");
    ck_assert_str_eq(c->key, "count");
    ck_assert_int_eq(c->key_mark.line, 2); /* the key stays where it was */
    ck_assert_str_eq(c->mark.file, "--set tissue.count");
    ck_assert_uint_eq(cdm_ymap_get(r, "tissue")->n, 1);
    /* A value is parsed as YAML: a list replaces a scalar. */
    ck_assert_int_eq(cdm_yaml_set(r, "scal=[1, 2]", &err), 0);
    cdm_ynode *s = cdm_ymap_get(r, "scal");
    ck_assert_int_eq(s->kind, CDM_YSEQ);
    ck_assert_uint_eq(s->n, 2);
    ck_assert_str_eq(s->items[1]->value, "2");
    /* A value with '=' in it keeps everything after the first '='. */
    ck_assert_int_eq(cdm_yaml_set(r, "scal=a=b", &err), 0);
    ck_assert_str_eq(cdm_ymap_get(r, "scal")->value, "a=b");
    ck_assert_int_eq(err.status, 0);
    cdm_ynode_free(r);
}
END_TEST

START_TEST(set_null_removes)
{
    cdm_ynode *r = parse_ok(set_doc);
    cdm_err err = {0};
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.count=~", &err), 0);
    ck_assert_ptr_null(cdm_ymap_get(cdm_ymap_get(r, "tissue"), "count"));
    ck_assert_int_eq(cdm_yaml_set(r, "list.1=null", &err), 0);
    cdm_ynode *l = cdm_ymap_get(r, "list");
    ck_assert_uint_eq(l->n, 2);
    ck_assert_str_eq(l->items[1]->value, "c");
    /* A quoted "~" is a string, not a removal. */
    ck_assert_int_eq(cdm_yaml_set(r, "scal='~'", &err), 0);
    ck_assert_str_eq(cdm_ymap_get(r, "scal")->value, "~");
    ck_assert_int_eq(cdm_yaml_set(r, "nothing.here=~", &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "there is nothing at nothing.here to remove");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(set_create_nested)
{
    cdm_ynode *r = parse_ok(set_doc);
    cdm_err err = {0};
    ck_assert_int_eq(cdm_yaml_set(r, "output.sub.file=out.h5", &err), 0);
    cdm_ynode *o = cdm_ymap_get(r, "output");
    ck_assert_ptr_nonnull(o);
    ck_assert_int_eq(o->kind, CDM_YMAP);
    cdm_ynode *f = cdm_ymap_get(cdm_ymap_get(o, "sub"), "file");
    ck_assert_ptr_nonnull(f);
    ck_assert_str_eq(f->value, "out.h5");
    ck_assert_str_eq(f->key, "file");
    ck_assert_str_eq(f->mark.file, "--set output.sub.file");
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.seed=3", &err), 0);
    ck_assert_uint_eq(cdm_ymap_get(r, "tissue")->n, 2);
    ck_assert_str_eq(cdm_ymap_get(cdm_ymap_get(r, "tissue"), "seed")->value, "3");
    ck_assert_str_eq(cdm_ymap_get(cdm_ymap_get(r, "tissue"), "count")->value, "4");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(set_list_index)
{
    cdm_ynode *r = parse_ok(set_doc);
    cdm_err err = {0};
    ck_assert_int_eq(cdm_yaml_set(r, "list.1=B", &err), 0);
    cdm_ynode *l = cdm_ymap_get(r, "list");
    ck_assert_uint_eq(l->n, 3);
    ck_assert_str_eq(l->items[0]->value, "a");
    ck_assert_str_eq(l->items[1]->value, "B");
    ck_assert_str_eq(l->items[2]->value, "c");

    ck_assert_int_eq(cdm_yaml_set(r, "list.3=d", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "--set: in 'list.3=d': '3' is not an item index 0..2 of the list at t.yaml:3");
    memset(&err, 0, sizeof err);
    ck_assert_int_eq(cdm_yaml_set(r, "list.x=d", &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "'x' is not an item index 0..2");
    ck_assert_uint_eq(l->n, 3);
    memset(&err, 0, sizeof err);
    ck_assert_int_eq(cdm_yaml_set(r, "scal.x=1", &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "'x' is under a single value, not a mapping");
    cdm_ynode_free(r);
}
END_TEST

START_TEST(set_malformed)
{
    cdm_ynode *r = parse_ok(set_doc);
    cdm_err err = {0};
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.count", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "--set: 'tissue.count' is not of the form path.to.key=value");
    memset(&err, 0, sizeof err);
    ck_assert_int_eq(cdm_yaml_set(r, "=5", &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "is not of the form path.to.key=value");
    memset(&err, 0, sizeof err);
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.count=", &err), CARDEM_EINVAL);
    ck_assert_str_eq(err.msg, "--set: 'tissue.count=' has no value after '='");
    memset(&err, 0, sizeof err);
    ck_assert_int_eq(cdm_yaml_set(r, "tissue.count=[1,", &err), CARDEM_EINVAL);
    tu_assert_has(err.msg, "--set tissue.count:");
    tu_assert_has(err.msg, "malformed YAML");
    /* Nothing changed. */
    ck_assert_str_eq(cdm_ymap_get(cdm_ymap_get(r, "tissue"), "count")->value, "4");
    cdm_ynode_free(r);
}
END_TEST

/* ---- aliases and caps on input (docs/reliability.md) -------------------- */

#include <stdlib.h>
#include <time.h>

START_TEST(parse_aliases)
{
    cdm_ynode *r = parse_ok("a: &x {p: 1, q: [2, 3]}\n"
                            "b: *x\n"
                            "c: &s hello\n"
                            "d: [*s, *s]\n"
                            "a2: &x 7\n"
                            "e: *x\n");
    cdm_ynode *b = cdm_ymap_get(r, "b");
    ck_assert_int_eq(b->kind, CDM_YMAP);
    ck_assert_str_eq(b->key, "b");
    ck_assert_str_eq(cdm_ymap_get(b, "p")->value, "1");
    ck_assert_uint_eq(cdm_ymap_get(b, "q")->n, 2);
    cdm_ynode *d = cdm_ymap_get(r, "d");
    ck_assert_uint_eq(d->n, 2);
    ck_assert_str_eq(d->items[1]->value, "hello");
    ck_assert_ptr_null(d->items[1]->key);
    /* a redefined anchor holds from its new definition on */
    ck_assert_str_eq(cdm_ymap_get(r, "e")->value, "7");
    cdm_ynode_free(r);
    parse_refused("a: *nothing\n", 1, 4, "names no anchor '&nothing'");
    parse_refused("a: &x [1, *x]\n", 1, 11, "recursive alias");
    parse_refused("a: &x [1]\n*x : 2\n", 2, 1, "a key must be a plain name");
    /* found by fuzz_pipeline: an anchored key was freed once its text became the key */
    parse_refused("&k a: 1\nb: *k\n", 1, 1, "a key may not carry an anchor ('&k')");
}
END_TEST

/* n levels of ten aliases each: 10^n nodes once expanded ("billion laughs"). */
static char *laughs(int levels)
{
    char *t = malloc(4096);
    size_t k = (size_t)sprintf(t, "l0: &l0 [ha]\n");
    for (int i = 1; i < levels; i++) {
        k += (size_t)sprintf(t + k, "l%d: &l%d [", i, i);
        for (int j = 0; j < 10; j++)
            k += (size_t)sprintf(t + k, "%s*l%d", j ? ", " : "", i - 1);
        k += (size_t)sprintf(t + k, "]\n");
    }
    return t;
}

START_TEST(cap_alias_expansion)
{
    char *t = laughs(10);
    cdm_err err;
    ck_assert_ptr_null(parse(t, &err));
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    tu_assert_has(err.msg, "aliases expand to more than 100000 nodes");
    tu_assert_has(err.msg, "CARDEM_YAML_MAX_ALIAS_NODES=N");
    free(t);
    t = laughs(4); /* 1,111 nodes of aliases: fine */
    cdm_ynode_free(parse_ok(t));
    setenv("CARDEM_YAML_MAX_ALIAS_NODES", "1000", 1);
    ck_assert_ptr_null(parse(t, &err));
    tu_assert_has(err.msg, "more than 1000 nodes");
    setenv("CARDEM_YAML_MAX_ALIAS_NODES", "ten", 1);
    ck_assert_ptr_null(parse(t, &err));
    tu_assert_has(err.msg, "CARDEM_YAML_MAX_ALIAS_NODES='ten': give a whole number above 0");
    unsetenv("CARDEM_YAML_MAX_ALIAS_NODES");
    free(t);
}
END_TEST

START_TEST(cap_nodes)
{
    char t[4096] = "a: [";
    for (int i = 0; i < 300; i++)
        strcat(t, i ? ", 1" : "1");
    strcat(t, "]\n");
    cdm_ynode_free(parse_ok(t));
    setenv("CARDEM_YAML_MAX_NODES", "200", 1);
    cdm_err err;
    ck_assert_ptr_null(parse(t, &err));
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    tu_assert_has(err.msg, "more than 200 YAML nodes");
    tu_assert_has(err.msg, "CARDEM_YAML_MAX_NODES=N");
    unsetenv("CARDEM_YAML_MAX_NODES");
}
END_TEST

START_TEST(cap_depth)
{
    /* a million open brackets: refused at level 65, before the rest is read */
    size_t n = 1000000;
    char *t = malloc(n + 1);
    memset(t, '[', n);
    t[n] = '\0';
    cdm_err err;
    ck_assert_ptr_null(parse(t, &err));
    tu_assert_at(err.msg, "t.yaml", 1, 65);
    tu_assert_has(err.msg, "nesting deeper than 64 levels");
    tu_assert_has(err.msg, "CARDEM_YAML_MAX_DEPTH=N");
    free(t);
    cdm_ynode_free(parse_ok("a: [[[[1]]]]\n"));
    setenv("CARDEM_YAML_MAX_DEPTH", "3", 1);
    parse_refused("a: [[[[1]]]]\n", 1, 6, "nesting deeper than 3 levels");
    unsetenv("CARDEM_YAML_MAX_DEPTH");
}
END_TEST

START_TEST(nul_byte_refused)
{
    const char t[] = "a: 1\n#\0\nprobes: [1]\n";
    cdm_err err = {0};
    ck_assert_ptr_null(cdm_yaml_load_buffer(t, sizeof t - 1, "t.yaml", &err));
    ck_assert_int_eq(err.status, CARDEM_EINVAL);
    tu_assert_at(err.msg, "t.yaml", 2, 2);
    tu_assert_has(err.msg, "a NUL byte");
    parse_refused("a: \"x\\0y\"\n", 1, 4, "NUL character");
}
END_TEST

/* A mapping of n keys k0..k{n-1}, then one more key (a duplicate of k0 when dup). */
static char *many_keys(size_t n, int dup)
{
    char *t = malloc(n * 24 + 64), *p = t;
    for (size_t i = 0; i < n; i++)
        p += sprintf(p, "k%zu: %zu\n", i, i);
    sprintf(p, dup ? "k0: again\n" : "end: 1\n");
    return t;
}

static double parse_seconds(const char *t)
{
    struct timespec a, b; /* this thread's CPU time: a busy machine's other work is not counted */
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
    cdm_ynode_free(parse_ok(t));
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
    return (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
}

START_TEST(parse_time_linear)
{
    /* duplicate keys of a large mapping found (hashed) ... */
    char *t = many_keys(50000, 1);
    parse_refused(t, 50001, 1, "duplicate key 'k0'");
    free(t);
    /* ... and 10x the keys take < 20x the time (quadratic would be 100x).
     * Sizes that stay in the caches (40,000 keys: ~5 MB of tree), so that
     * the ratio is the algorithm's, not the memory's; the best of seven
     * interleaved trials of each, in CPU time, so that a busy machine does not decide. */
    char *small = many_keys(4000, 0), *large = many_keys(40000, 0);
    double ts = 1e9, tl = 1e9;
    for (int r = 0; r < 7; r++) {
        double a = parse_seconds(small), b = parse_seconds(large);
        ts = a < ts ? a : ts;
        tl = b < tl ? b : tl;
    }
    fprintf(stderr, "parse_time_linear: 40,000 keys %.5f s, 4,000 keys %.5f s: %.1fx\n", tl, ts, tl / ts);
    ck_assert_msg(tl < 20 * ts, "40,000 keys %.5f s against 4,000 keys %.5f s: %.1fx", tl, ts, tl / ts);
    free(small);
    free(large);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("yaml_tree");
    TCase *tc = tu_tcase("parse", 10);
    tcase_add_test(tc, parse_marks);
    tcase_add_test(tc, parse_malformed);
    tcase_add_test(tc, parse_duplicate_keys);
    tcase_add_test(tc, parse_empty_and_multi);
    tcase_add_test(tc, parse_file);
    tcase_add_test(tc, parse_aliases);
    tcase_add_test(tc, nul_byte_refused);
    suite_add_tcase(s, tc);
    tc = tu_tcase("caps", 60);
    tcase_add_test(tc, cap_alias_expansion);
    tcase_add_test(tc, cap_nodes);
    tcase_add_test(tc, cap_depth);
    tcase_add_test(tc, parse_time_linear);
    suite_add_tcase(s, tc);
    tc = tu_tcase("scalars", 10);
    tcase_add_test(tc, scalar_double_units);
    tcase_add_test(tc, scalar_long);
    tcase_add_test(tc, scalar_bool_and_string);
    suite_add_tcase(s, tc);
    tc = tu_tcase("keys", 10);
    tcase_add_test(tc, check_keys_hints);
    tcase_add_test(tc, nearest_words);
    tcase_add_test(tc, error_records);
    suite_add_tcase(s, tc);
    tc = tu_tcase("set", 10);
    tcase_add_test(tc, set_replace);
    tcase_add_test(tc, set_create_nested);
    tcase_add_test(tc, set_list_index);
    tcase_add_test(tc, set_malformed);
    tcase_add_test(tc, set_null_removes);
    suite_add_tcase(s, tc);
    return tu_run_suite(s);
}
