/* yaml_tree.h — YAML documents as trees whose every node knows its file,
 * line and column, so every error can point at the text that caused it. */
#ifndef CARDEM_CORE_YAML_TREE_H
#define CARDEM_CORE_YAML_TREE_H

#include <stddef.h>

#include "error.h"

/** Kind of a YAML node. */
typedef enum { CDM_YSCALAR, CDM_YMAP, CDM_YSEQ } cdm_ykind;

/** One node. Map entries are child nodes that carry their key. */
typedef struct cdm_ynode {
    cdm_ykind kind;           /**< scalar, map or sequence */
    char *key;                /**< key, when the node is a map value */
    cdm_mark key_mark;        /**< where the key stands */
    char *value;              /**< scalar text */
    int quoted;               /**< scalar was written in quotes */
    cdm_mark mark;            /**< where the value starts */
    struct cdm_ynode **items; /**< children (map values or sequence items) */
    size_t n;                 /**< number of children */
    size_t cap;               /**< allocated children */
} cdm_ynode;

/** Parse a file; NULL with err set (file:line:col of the problem). */
cdm_ynode *cdm_yaml_load_file(const char *path, cdm_err *err);
/** Parse text; `name` is used as the file in marks. */
cdm_ynode *cdm_yaml_load_string(const char *text, const char *name, cdm_err *err);
/** Parse len bytes of text (a NUL byte among them is refused, with its line). */
cdm_ynode *cdm_yaml_load_buffer(const char *text, size_t len, const char *name, cdm_err *err);

/** Caps on YAML input, enforced while parsing (docs/reliability.md). Each
 *  has a default and an environment variable that replaces it. */
typedef struct {
    size_t max_bytes;       /**< bytes in one file (CARDEM_YAML_MAX_BYTES, 64 MiB) */
    size_t max_nodes;       /**< nodes, aliases expanded (CARDEM_YAML_MAX_NODES, 4,194,304) */
    size_t max_depth;       /**< nesting levels (CARDEM_YAML_MAX_DEPTH, 64) */
    size_t max_alias_nodes; /**< nodes made by expanding aliases (CARDEM_YAML_MAX_ALIAS_NODES, 100,000) */
} cdm_yaml_limits;
/** The caps in force; CARDEM_EINVAL with err set when a variable is not a whole number above 0. */
int cdm_yaml_limits_get(cdm_yaml_limits *lim, cdm_err *err);
/** Free a tree. */
void cdm_ynode_free(cdm_ynode *node);
/** Deep copy. */
cdm_ynode *cdm_ynode_clone(const cdm_ynode *node);
/** Append child (takes ownership); returns 0 or CARDEM_ENOMEM. */
int cdm_ynode_append(cdm_ynode *parent, cdm_ynode *child);
/** Value of key in a map, or NULL. */
cdm_ynode *cdm_ymap_get(const cdm_ynode *map, const char *key);
/** Name of a node's kind ("a scalar", "a mapping", "a list"). */
const char *cdm_ykind_name(cdm_ykind kind);

/** Refuse any key of map not in allowed[0..n), with a "did you mean" hint. */
int cdm_ymap_check_keys(const cdm_ynode *map, const char *const *allowed, size_t n,
                        const char *section, cdm_err *err);
/** Refuse node unless it is of kind; `what` names it in the message. */
int cdm_ynode_expect(const cdm_ynode *node, cdm_ykind kind, const char *what, cdm_err *err);

/** Scalar as a real number. The text may carry a unit after the number
 *  ("0.02 ms"); it must then equal unit (NULL: no unit allowed). */
int cdm_yscalar_double(const cdm_ynode *node, const char *what, const char *unit,
                       double *out, cdm_err *err);
/** Scalar as an integer (no fraction, no unit). */
int cdm_yscalar_long(const cdm_ynode *node, const char *what, long *out, cdm_err *err);
/** Scalar as a boolean (true/false/yes/no/on/off). */
int cdm_yscalar_bool(const cdm_ynode *node, const char *what, int *out, cdm_err *err);
/** Scalar as a string (borrowed). */
int cdm_yscalar_string(const cdm_ynode *node, const char *what, const char **out, cdm_err *err);

/** Apply "a.b.c=value" (value parsed as YAML; list items by index); a
 *  plain null value (~ or null) removes the entry. */
int cdm_yaml_set(cdm_ynode *root, const char *assignment, cdm_err *err);

/** Whole file into a NUL-terminated buffer (at most the max_bytes cap); NULL with err set. */
char *cdm_read_text_file(const char *path, size_t *len, cdm_err *err);

/** Intern a file name so marks can point at it for the program's life. */
const char *cdm_intern(const char *s);

#endif
