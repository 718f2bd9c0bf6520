/* yaml_tree.c — libyaml documents turned into marked trees, typed scalar
 * access with units, key checking with hints, and --set overrides. */
#include "yaml_tree.h"

#include <errno.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <yaml.h>

#include "strset.h"

/* ---- interned file names ---------------------------------------------- */

typedef struct intern_s {
    struct intern_s *next;
    char text[];
} intern_s;
static intern_s *interned;

const char *cdm_intern(const char *s)
{
    for (intern_s *p = interned; p; p = p->next)
        if (strcmp(p->text, s) == 0)
            return p->text;
    size_t len = strlen(s);
    intern_s *p = malloc(sizeof *p + len + 1);
    if (!p)
        return "?";
    memcpy(p->text, s, len + 1);
    p->next = interned;
    interned = p;
    return p->text;
}

/* ---- nodes --------------------------------------------------------------- */

static cdm_ynode *node_new(cdm_ykind kind, cdm_mark mark)
{
    cdm_ynode *n = calloc(1, sizeof *n);
    if (n) {
        n->kind = kind;
        n->mark = mark;
    }
    return n;
}

void cdm_ynode_free(cdm_ynode *node)
{
    if (!node)
        return;
    for (size_t i = 0; i < node->n; i++)
        cdm_ynode_free(node->items[i]);
    free(node->items);
    free(node->key);
    free(node->value);
    free(node);
}

int cdm_ynode_append(cdm_ynode *parent, cdm_ynode *child)
{
    if (parent->n == parent->cap) {
        size_t cap = parent->cap ? parent->cap * 2 : 8;
        cdm_ynode **items = realloc(parent->items, cap * sizeof *items);
        if (!items)
            return CARDEM_ENOMEM;
        parent->items = items;
        parent->cap = cap;
    }
    parent->items[parent->n++] = child;
    return 0;
}

cdm_ynode *cdm_ynode_clone(const cdm_ynode *node)
{
    cdm_ynode *c = node_new(node->kind, node->mark);
    if (!c)
        return NULL;
    c->key_mark = node->key_mark;
    c->quoted = node->quoted;
    if ((node->key && !(c->key = strdup(node->key))) || (node->value && !(c->value = strdup(node->value)))) {
        cdm_ynode_free(c);
        return NULL;
    }
    for (size_t i = 0; i < node->n; i++) {
        cdm_ynode *k = cdm_ynode_clone(node->items[i]);
        if (!k || cdm_ynode_append(c, k) != 0) {
            cdm_ynode_free(k);
            cdm_ynode_free(c);
            return NULL;
        }
    }
    return c;
}

cdm_ynode *cdm_ymap_get(const cdm_ynode *map, const char *key)
{
    if (!map || map->kind != CDM_YMAP)
        return NULL;
    for (size_t i = 0; i < map->n; i++)
        if (strcmp(map->items[i]->key, key) == 0)
            return map->items[i];
    return NULL;
}

const char *cdm_ykind_name(cdm_ykind kind)
{
    switch (kind) {
    case CDM_YSCALAR:
        return "a single value";
    case CDM_YMAP:
        return "a mapping (key: value)";
    case CDM_YSEQ:
        return "a list";
    }
    return "?";
}

static cdm_mark mark_of(const char *file, yaml_mark_t m)
{
    cdm_mark r = {file, (int)m.line + 1, (int)m.column + 1};
    return r;
}

/* ---- caps on input -------------------------------------------------------- */

/* Each cap, its environment variable and default (docs/reliability.md). */
static const struct {
    const char *env;
    size_t dflt;
    size_t offset;
} caps[] = {
    {"CARDEM_YAML_MAX_BYTES", (size_t)64 << 20, offsetof(cdm_yaml_limits, max_bytes)},
    {"CARDEM_YAML_MAX_NODES", (size_t)4 << 20, offsetof(cdm_yaml_limits, max_nodes)},
    {"CARDEM_YAML_MAX_DEPTH", 64, offsetof(cdm_yaml_limits, max_depth)},
    {"CARDEM_YAML_MAX_ALIAS_NODES", 100000, offsetof(cdm_yaml_limits, max_alias_nodes)},
};

int cdm_yaml_limits_get(cdm_yaml_limits *lim, cdm_err *err)
{
    for (size_t i = 0; i < sizeof caps / sizeof caps[0]; i++) {
        size_t *v = (size_t *)((char *)lim + caps[i].offset);
        *v = caps[i].dflt;
        const char *s = getenv(caps[i].env);
        if (!s)
            continue;
        char *end = NULL;
        errno = 0;
        unsigned long long x = strtoull(s, &end, 10);
        if (errno || end == s || *end || x == 0 || s[0] == '-')
            return cdm_errf(err, CARDEM_EINVAL, "%s='%s': give a whole number above 0 (the default is %zu)",
                            caps[i].env, s, caps[i].dflt);
        *v = (size_t)x;
    }
    return 0;
}

/* ---- libyaml events -> tree ------------------------------------------------ */

/* The tree is built from the parser's events, one node at a time, so every
 * cap (nodes, aliases, depth) stops the parse where it is exceeded, before
 * the rest of the input is read or expanded. */

#define KEYS_LINEAR 16 /* mappings up to this many keys check duplicates by a scan */

typedef struct {
    cdm_ynode *node;  /* mapping or list being filled */
    char *key;        /* mapping: the key waiting for its value */
    cdm_mark key_mark;
    cdm_strset keys;  /* mapping: its keys, once it has more than KEYS_LINEAR */
    size_t anchor;    /* index + 1 in the anchors, 0 if none */
    size_t first;     /* node count when it opened */
} frame_s;

typedef struct {
    char *name;
    const cdm_ynode *node;
    size_t size;      /* nodes in it, aliases expanded */
    int open;         /* still being read: an alias to it would recurse */
} anchor_s;

typedef struct {
    const char *file;
    cdm_yaml_limits lim;
    cdm_err *err;
    size_t nodes, alias_nodes;
    frame_s *stack;
    size_t depth, cap;
    anchor_s *anchors;
    size_t n_anchors, cap_anchors;
    cdm_strset anchor_names;
    cdm_ynode *root;
} builder_s;

static int nomem(builder_s *b)
{
    return cdm_errf(b->err, CARDEM_ENOMEM, "out of memory while reading %s", b->file);
}

static int count_nodes(builder_s *b, size_t k, yaml_mark_t at)
{
    if (b->nodes + k > b->lim.max_nodes)
        return cdm_err_at(b->err, CARDEM_EINVAL, mark_of(b->file, at),
                          "more than %zu YAML nodes (aliases expanded); that cap guards the memory: raise it with "
                          "CARDEM_YAML_MAX_NODES=N",
                          b->lim.max_nodes);
    b->nodes += k;
    return 0;
}

/* Is this key already in the mapping of f? Linear for small mappings,
 * hashed beyond KEYS_LINEAR keys. */
static int key_seen(builder_s *b, frame_s *f, const char *key, int *seen)
{
    cdm_ynode *m = f->node;
    *seen = 0;
    if (m->n < KEYS_LINEAR) {
        for (size_t i = 0; i < m->n; i++)
            if (strcmp(m->items[i]->key, key) == 0)
                *seen = 1;
        return 0;
    }
    if (f->keys.n == 0)
        for (size_t i = 0; i < m->n; i++)
            if (cdm_strset_add(&f->keys, m->items[i]->key, i, NULL) < 0)
                return nomem(b);
    int rc = cdm_strset_add(&f->keys, key, m->n, NULL);
    if (rc < 0)
        return nomem(b);
    *seen = rc == 1;
    return 0;
}

/* Give a finished node to its parent (takes ownership). */
static int attach(builder_s *b, cdm_ynode *c)
{
    if (b->depth == 0) {
        b->root = c;
        return 0;
    }
    frame_s *f = &b->stack[b->depth - 1];
    if (f->node->kind == CDM_YMAP && !f->key) {
        int seen = 0, rc = key_seen(b, f, c->value, &seen);
        if (!rc && seen)
            rc = cdm_err_at(b->err, CARDEM_EINVAL, c->mark,
                            "duplicate key '%s' (each key may appear once in a mapping)", c->value);
        if (!rc) {
            f->key = c->value;
            f->key_mark = c->mark;
            c->value = NULL;
        }
        cdm_ynode_free(c);
        return rc;
    }
    if (f->node->kind == CDM_YMAP) {
        c->key = f->key;
        c->key_mark = f->key_mark;
        f->key = NULL;
    }
    if (cdm_ynode_append(f->node, c) != 0) {
        cdm_ynode_free(c);
        return nomem(b);
    }
    return 0;
}

/* A mapping waiting for a key gets something that is not a plain scalar. */
static int key_must_be_scalar(builder_s *b, yaml_mark_t at)
{
    if (b->depth && b->stack[b->depth - 1].node->kind == CDM_YMAP && !b->stack[b->depth - 1].key)
        return cdm_err_at(b->err, CARDEM_EINVAL, mark_of(b->file, at), "a key must be a plain name");
    return 0;
}

/* Make room for one more element in a doubling array; 0 or CARDEM_ENOMEM. */
static int grow(void **items, size_t n, size_t *cap, size_t size, size_t first)
{
    if (n < *cap)
        return 0;
    size_t c = *cap ? 2 * *cap : first;
    void *p = realloc(*items, c * size);
    if (!p)
        return CARDEM_ENOMEM;
    *items = p;
    *cap = c;
    return 0;
}

static int add_anchor(builder_s *b, const yaml_char_t *name, const cdm_ynode *node, size_t *index)
{
    long long i = cdm_strset_find(&b->anchor_names, (const char *)name);
    if (i < 0) {
        if (grow((void **)&b->anchors, b->n_anchors, &b->cap_anchors, sizeof *b->anchors, 8))
            return nomem(b);
        i = (long long)b->n_anchors;
        if (!(b->anchors[i].name = strdup((const char *)name)))
            return nomem(b);
        if (cdm_strset_add(&b->anchor_names, b->anchors[i].name, (size_t)i, NULL) < 0) {
            free(b->anchors[i].name);
            return nomem(b);
        }
        b->n_anchors++;
    } /* else redefined: the later definition holds from here on (YAML 1.1, section 3.2.2.2) */
    anchor_s *a = &b->anchors[i];
    a->node = node;
    a->size = 1;
    a->open = node->kind != CDM_YSCALAR;
    *index = (size_t)i + 1;
    return 0;
}

static int open_collection(builder_s *b, const yaml_event_t *ev, cdm_ykind kind)
{
    int rc = key_must_be_scalar(b, ev->start_mark);
    if (rc)
        return rc;
    if (b->depth + 1 > b->lim.max_depth)
        return cdm_err_at(b->err, CARDEM_EINVAL, mark_of(b->file, ev->start_mark),
                          "nesting deeper than %zu levels; raise the cap with CARDEM_YAML_MAX_DEPTH=N",
                          b->lim.max_depth);
    size_t first = b->nodes;
    if ((rc = count_nodes(b, 1, ev->start_mark)))
        return rc;
    if (grow((void **)&b->stack, b->depth, &b->cap, sizeof *b->stack, 16))
        return nomem(b);
    frame_s *f = &b->stack[b->depth];
    memset(f, 0, sizeof *f);
    f->first = first;
    if (!(f->node = node_new(kind, mark_of(b->file, ev->start_mark))))
        return nomem(b);
    b->depth++;
    const yaml_char_t *anchor =
        kind == CDM_YMAP ? ev->data.mapping_start.anchor : ev->data.sequence_start.anchor;
    return anchor ? add_anchor(b, anchor, f->node, &f->anchor) : 0;
}

static int close_collection(builder_s *b)
{
    frame_s *f = &b->stack[--b->depth];
    if (f->anchor) {
        b->anchors[f->anchor - 1].open = 0;
        b->anchors[f->anchor - 1].size = b->nodes - f->first;
    }
    cdm_strset_free(&f->keys);
    return attach(b, f->node);
}

static int scalar(builder_s *b, const yaml_event_t *ev)
{
    int rc = count_nodes(b, 1, ev->start_mark);
    if (rc)
        return rc;
    const char *text = (const char *)ev->data.scalar.value;
    size_t len = ev->data.scalar.length;
    if (memchr(text, '\0', len))
        return cdm_err_at(b->err, CARDEM_EINVAL, mark_of(b->file, ev->start_mark),
                          "a value holds a NUL character ('\\0'); remove it");
    cdm_ynode *n = node_new(CDM_YSCALAR, mark_of(b->file, ev->start_mark));
    if (!n || !(n->value = strndup(text, len))) {
        cdm_ynode_free(n);
        return nomem(b);
    }
    n->quoted = ev->data.scalar.style == YAML_SINGLE_QUOTED_SCALAR_STYLE ||
                ev->data.scalar.style == YAML_DOUBLE_QUOTED_SCALAR_STYLE;
    size_t index = 0;
    if (ev->data.scalar.anchor && b->depth && b->stack[b->depth - 1].node->kind == CDM_YMAP &&
        !b->stack[b->depth - 1].key) {
        cdm_ynode_free(n);
        return cdm_err_at(b->err, CARDEM_EINVAL, mark_of(b->file, ev->start_mark),
                          "a key may not carry an anchor ('&%s'); put it on the value", ev->data.scalar.anchor);
    }
    if (ev->data.scalar.anchor && (rc = add_anchor(b, ev->data.scalar.anchor, n, &index))) {
        cdm_ynode_free(n);
        return rc;
    }
    return attach(b, n);
}

static int alias(builder_s *b, const yaml_event_t *ev)
{
    const char *name = (const char *)ev->data.alias.anchor;
    cdm_mark at = mark_of(b->file, ev->start_mark);
    long long i = cdm_strset_find(&b->anchor_names, name);
    if (i < 0)
        return cdm_err_at(b->err, CARDEM_EINVAL, at, "alias '*%s' names no anchor '&%s' before it", name, name);
    const anchor_s *a = &b->anchors[i];
    if (a->node->kind != CDM_YSCALAR) {
        int rc = key_must_be_scalar(b, ev->start_mark);
        if (rc)
            return rc;
    }
    if (a->open)
        return cdm_err_at(b->err, CARDEM_EINVAL, at, "alias '*%s' stands inside its own anchor (a recursive alias)",
                          name);
    if (b->alias_nodes + a->size > b->lim.max_alias_nodes)
        return cdm_err_at(b->err, CARDEM_EINVAL, at,
                          "aliases expand to more than %zu nodes; raise the cap with CARDEM_YAML_MAX_ALIAS_NODES=N",
                          b->lim.max_alias_nodes);
    int rc = count_nodes(b, a->size, ev->start_mark);
    if (rc)
        return rc;
    b->alias_nodes += a->size;
    cdm_ynode *c = cdm_ynode_clone(a->node);
    if (!c)
        return nomem(b);
    free(c->key);
    c->key = NULL;
    return attach(b, c);
}

static void builder_free(builder_s *b)
{
    for (size_t i = 0; i < b->depth; i++) {
        cdm_ynode_free(b->stack[i].node);
        free(b->stack[i].key);
        cdm_strset_free(&b->stack[i].keys);
    }
    /* a frame's node joins its parent only when it closes: each is freed once */
    free(b->stack);
    for (size_t i = 0; i < b->n_anchors; i++)
        free(b->anchors[i].name);
    free(b->anchors);
    cdm_strset_free(&b->anchor_names);
}

static int parse_error(builder_s *b, yaml_parser_t *parser)
{
    if (parser->error == YAML_MEMORY_ERROR)
        return nomem(b);
    cdm_mark m = mark_of(b->file, parser->problem_mark);
    if (parser->context)
        return cdm_err_at(b->err, CARDEM_EINVAL, m, "malformed YAML: %s %s; check indentation, colons and brackets",
                          parser->problem ? parser->problem : "error", parser->context);
    return cdm_err_at(b->err, CARDEM_EINVAL, m, "malformed YAML: %s; check indentation, colons and brackets",
                      parser->problem ? parser->problem : "error");
}

static cdm_ynode *load(yaml_parser_t *parser, const char *file, const cdm_yaml_limits *lim, cdm_err *err)
{
    builder_s b = {.file = file, .lim = *lim, .err = err};
    int rc = 0, documents = 0, done = 0;
    while (!rc && !done) {
        yaml_event_t ev;
        if (!yaml_parser_parse(parser, &ev)) {
            rc = parse_error(&b, parser);
            break;
        }
        switch (ev.type) {
        case YAML_DOCUMENT_START_EVENT:
            if (++documents > 1) {
                cdm_mark m = {file, (int)ev.start_mark.line + 1, 1};
                rc = cdm_err_at(err, CARDEM_EINVAL, m, "more than one YAML document ('---'); keep one per file");
            }
            break;
        case YAML_SEQUENCE_START_EVENT:
            rc = open_collection(&b, &ev, CDM_YSEQ);
            break;
        case YAML_MAPPING_START_EVENT:
            rc = open_collection(&b, &ev, CDM_YMAP);
            break;
        case YAML_SEQUENCE_END_EVENT:
        case YAML_MAPPING_END_EVENT:
            rc = close_collection(&b);
            break;
        case YAML_SCALAR_EVENT:
            rc = scalar(&b, &ev);
            break;
        case YAML_ALIAS_EVENT:
            rc = alias(&b, &ev);
            break;
        case YAML_STREAM_END_EVENT:
            done = 1;
            break;
        default:
            break;
        }
        yaml_event_delete(&ev);
    }
    builder_free(&b);
    if (!rc && !b.root) {
        cdm_mark m = {file, 0, 0};
        rc = cdm_err_at(err, CARDEM_EINVAL, m, "the file is empty; it must hold a YAML mapping");
    }
    if (rc) {
        cdm_ynode_free(b.root);
        return NULL;
    }
    return b.root;
}

char *cdm_read_text_file(const char *path, size_t *len, cdm_err *err)
{
    cdm_yaml_limits lim;
    if (cdm_yaml_limits_get(&lim, err))
        return NULL;
    FILE *f = fopen(path, "rb");
    if (!f) {
        cdm_errf(err, CARDEM_ENOTFOUND, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        cdm_errf(err, CARDEM_ENOTFOUND, "%s: is a directory; give a YAML file", path);
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf && n <= lim.max_bytes) {
        n += fread(buf + n, 1, cap - n - 1, f);
        if (n < cap - 1)
            break;
        cap *= 2;
        char *b = realloc(buf, cap);
        if (!b) {
            free(buf);
            buf = NULL;
        } else {
            buf = b;
        }
    }
    int bad = ferror(f);
    fclose(f);
    if (buf && !bad && n > lim.max_bytes) {
        free(buf);
        cdm_errf(err, CARDEM_EINVAL, "%s: larger than %zu bytes, the cap on an input file; raise it with "
                 "CARDEM_YAML_MAX_BYTES=N", path, lim.max_bytes);
        return NULL;
    }
    if (!buf || bad) {
        free(buf);
        cdm_errf(err, bad ? CARDEM_EIO : CARDEM_ENOMEM, "%s: cannot read", path);
        return NULL;
    }
    buf[n] = '\0';
    if (len)
        *len = n;
    return buf;
}

cdm_ynode *cdm_yaml_load_buffer(const char *text, size_t len, const char *name, cdm_err *err)
{
    cdm_yaml_limits lim;
    if (cdm_yaml_limits_get(&lim, err))
        return NULL;
    const char *nul = memchr(text, '\0', len);
    if (nul) {
        cdm_mark m = {cdm_intern(name), 1, 1};
        for (const char *c = text; c < nul; c++, m.col++)
            if (*c == '\n') {
                m.line++;
                m.col = 0;
            }
        cdm_err_at(err, CARDEM_EINVAL, m, "a NUL byte: a pipeline is text (is this a binary file?); remove it");
        return NULL;
    }
    if (len > lim.max_bytes) {
        cdm_errf(err, CARDEM_EINVAL, "%s: larger than %zu bytes, the cap on an input file; raise it with "
                 "CARDEM_YAML_MAX_BYTES=N", name, lim.max_bytes);
        return NULL;
    }
    yaml_parser_t parser;
    if (!yaml_parser_initialize(&parser)) {
        cdm_errf(err, CARDEM_ENOMEM, "cannot initialise the YAML parser");
        return NULL;
    }
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, len);
    cdm_ynode *t = load(&parser, cdm_intern(name), &lim, err);
    yaml_parser_delete(&parser);
    return t;
}

cdm_ynode *cdm_yaml_load_string(const char *text, const char *name, cdm_err *err)
{
    return cdm_yaml_load_buffer(text, strlen(text), name, err);
}

cdm_ynode *cdm_yaml_load_file(const char *path, cdm_err *err)
{
    size_t len = 0;
    char *text = cdm_read_text_file(path, &len, err);
    if (!text)
        return NULL;
    cdm_ynode *t = cdm_yaml_load_buffer(text, len, path, err);
    free(text);
    return t;
}

/* ---- validation ---------------------------------------------------------- */

int cdm_ynode_expect(const cdm_ynode *node, cdm_ykind kind, const char *what, cdm_err *err)
{
    if (node->kind == kind)
        return 0;
    return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be %s, not %s", what, cdm_ykind_name(kind),
                      cdm_ykind_name(node->kind));
}

int cdm_ymap_check_keys(const cdm_ynode *map, const char *const *allowed, size_t n, const char *section, cdm_err *err)
{
    int rc = cdm_ynode_expect(map, CDM_YMAP, section, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < map->n; i++) {
        const char *key = map->items[i]->key;
        size_t j = 0;
        while (j < n && strcmp(allowed[j], key) != 0)
            j++;
        if (j < n)
            continue;
        const char *near = cdm_nearest(key, allowed, n);
        char list[512] = "";
        size_t used = 0;
        for (size_t k = 0; k < n && used < sizeof list - 1; k++)
            used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "", allowed[k]);
        if (near)
            return cdm_err_at(err, CARDEM_EINVAL, map->items[i]->key_mark,
                              "unknown key '%s' in %s; did you mean '%s'?", key, section, near);
        return cdm_err_at(err, CARDEM_EINVAL, map->items[i]->key_mark, "unknown key '%s' in %s; valid keys: %s", key,
                          section, list);
    }
    return 0;
}

/* ---- typed scalars ------------------------------------------------------- */

static int need_scalar(const cdm_ynode *node, const char *what, cdm_err *err)
{
    return cdm_ynode_expect(node, CDM_YSCALAR, what, err);
}

int cdm_yscalar_double(const cdm_ynode *node, const char *what, const char *unit, double *out, cdm_err *err)
{
    int rc = need_scalar(node, what, err);
    if (rc)
        return rc;
    const char *s = node->value;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || node->quoted)
        return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be a number, not '%s'", what, s);
    if (errno == ERANGE || !isfinite(v))
        return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s: '%s' is not a finite number", what, s);
    while (*end == ' ' || *end == '\t')
        end++;
    if (*end) {
        if (!unit)
            return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be a plain number, not '%s'", what, s);
        if (strcmp(end, unit) != 0)
            return cdm_err_at(err, CARDEM_EINVAL, node->mark,
                              "wrong unit '%s' for %s: it is in %s; convert the value to %s", end, what, unit, unit);
    }
    *out = v;
    return 0;
}

int cdm_yscalar_long(const cdm_ynode *node, const char *what, long *out, cdm_err *err)
{
    int rc = need_scalar(node, what, err);
    if (rc)
        return rc;
    char *end = NULL;
    errno = 0;
    long v = strtol(node->value, &end, 10);
    if (end == node->value || *end || errno == ERANGE || node->quoted)
        return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be a whole number, not '%s'", what, node->value);
    *out = v;
    return 0;
}

int cdm_yscalar_bool(const cdm_ynode *node, const char *what, int *out, cdm_err *err)
{
    int rc = need_scalar(node, what, err);
    if (rc)
        return rc;
    if (node->quoted)
        return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be true or false without quotes, not '%s'", what,
                          node->value);
    static const char *yes[] = {"true", "yes", "on"}, *no[] = {"false", "no", "off"};
    for (size_t i = 0; i < 3; i++) {
        if (strcasecmp(node->value, yes[i]) == 0) {
            *out = 1;
            return 0;
        }
        if (strcasecmp(node->value, no[i]) == 0) {
            *out = 0;
            return 0;
        }
    }
    return cdm_err_at(err, CARDEM_EINVAL, node->mark, "%s must be true or false, not '%s'", what, node->value);
}

int cdm_yscalar_string(const cdm_ynode *node, const char *what, const char **out, cdm_err *err)
{
    int rc = need_scalar(node, what, err);
    if (rc)
        return rc;
    *out = node->value;
    return 0;
}

/* ---- --set a.b.c=value --------------------------------------------------- */

int cdm_yaml_set(cdm_ynode *root, const char *assignment, cdm_err *err)
{
    const char *eq = strchr(assignment, '=');
    cdm_mark here = {"--set", 0, 0};
    if (!eq || eq == assignment)
        return cdm_err_at(err, CARDEM_EINVAL, here, "'%s' is not of the form path.to.key=value", assignment);
    char *path = strndup(assignment, (size_t)(eq - assignment));
    if (!path)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    char name[4200];
    snprintf(name, sizeof name, "--set %s", path);
    cdm_ynode *value = cdm_yaml_load_string(eq + 1, name, err);
    if (!value && err->status == CARDEM_EINVAL && eq[1] == '\0') {
        err->status = 0;
        err->msg[0] = '\0';
        cdm_err_at(err, CARDEM_EINVAL, here, "'%s' has no value after '='", assignment);
    }
    if (!value) {
        free(path);
        return err->status;
    }
    cdm_ynode *cur = root;
    int rc = 0;
    char *save = NULL;
    for (char *part = strtok_r(path, ".", &save); part; part = strtok_r(NULL, ".", &save)) {
        int last = save == NULL || *save == '\0';
        cdm_ynode *next = NULL;
        size_t index = 0;
        if (cur->kind == CDM_YSEQ) {
            char *end;
            index = strtoul(part, &end, 10);
            if (*end || index >= cur->n) {
                rc = cdm_err_at(err, CARDEM_EINVAL, here, "in '%s': '%s' is not an item index 0..%zu of the list at %s:%d",
                                assignment, part, cur->n ? cur->n - 1 : 0, cur->mark.file, cur->mark.line);
                break;
            }
            next = cur->items[index];
        } else if (cur->kind == CDM_YMAP) {
            next = cdm_ymap_get(cur, part);
        } else {
            rc = cdm_err_at(err, CARDEM_EINVAL, here, "in '%s': '%s' is under a single value, not a mapping",
                            assignment, part);
            break;
        }
        if (last) {
            value->mark.file = value->key_mark.file = cdm_intern(name);
            if (value->kind == CDM_YSCALAR && !value->quoted &&
                (strcmp(value->value, "~") == 0 || strcmp(value->value, "null") == 0)) {
                /* A YAML null removes the entry: --set stages.sac=~ drops a stage. */
                size_t i = 0;
                while (i < cur->n && cur->items[i] != next)
                    i++;
                if (!next || i == cur->n) {
                    rc = cdm_err_at(err, CARDEM_EINVAL, here, "'%s': there is nothing at %.*s to remove", assignment,
                                    (int)(eq - assignment), assignment);
                } else {
                    cdm_ynode_free(next);
                    memmove(&cur->items[i], &cur->items[i + 1], (cur->n - i - 1) * sizeof *cur->items);
                    cur->n--;
                }
                break;
            }
            if (next) {
                /* Replace in place, keeping the key. */
                char *key = next->key;
                cdm_mark km = next->key_mark;
                next->key = NULL;
                cdm_ynode tmp = *next;
                *next = *value;
                next->key = key;
                next->key_mark = km;
                *value = tmp;
                cdm_ynode_free(value);
            } else if (cur->kind == CDM_YMAP) {
                value->key = strdup(part);
                value->key_mark = value->mark;
                if (!value->key || cdm_ynode_append(cur, value) != 0) {
                    cdm_ynode_free(value);
                    rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
                }
            }
            value = NULL;
            break;
        }
        if (!next) {
            next = node_new(CDM_YMAP, here);
            if (!next || !(next->key = strdup(part)) || cdm_ynode_append(cur, next) != 0) {
                cdm_ynode_free(next);
                rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
                break;
            }
            next->mark.file = next->key_mark.file = cdm_intern(name);
        }
        cur = next;
    }
    cdm_ynode_free(value);
    free(path);
    return rc;
}
