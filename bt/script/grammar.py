"""The grammar of BehaviorTree.CPP v4 scripts, for lark's LALR(1) parser.

Precedence, loosest first (as BT.CPP's Pratt parser binds them): assignment (``:=``, ``=``, ``+=``, ``-=``,
``*=``, ``/=``); the ternary ``c ? a : b``; ``||``; ``&&``; the comparisons ``== != < > <= >=`` (chainable:
``a < b < c`` is ``a < b && b < c``); ``|`` and ``^``; ``&``; ``+``, ``-`` and the concatenation ``..``;
``*`` and ``/``; the prefix operators ``-``, ``!``, ``~``. Note that, unlike C, the bitwise operators bind
tighter than the comparisons. Statements are separated by ``;`` (or simply follow each other, as BT.CPP
allows). Strings are quoted with ``'`` (BT.CPP) or ``"``; ``@name`` is a key of the root blackboard.
"""

from __future__ import annotations

from functools import lru_cache

import lark

GRAMMAR = r"""
start: _SEMI* (stmt _SEMI*)*

?stmt: expr

?expr: assignment
     | ternary

assignment: NAME ASSIGN_OP expr

?ternary: or_expr
        | or_expr "?" expr ":" ternary   -> ternary

?or_expr: and_expr
        | or_expr "||" and_expr          -> logic_or

?and_expr: comparison
         | and_expr "&&" comparison      -> logic_and

?comparison: bit_or
           | bit_or (COMPARE_OP bit_or)+ -> compare

?bit_or: bit_and
       | bit_or BIT_OR_OP bit_and        -> binary

?bit_and: sum
        | bit_and BIT_AND_OP sum         -> binary

?sum: product
    | sum SUM_OP product                 -> binary

?product: unary
        | product PRODUCT_OP unary       -> binary

?unary: atom
      | UNARY_OP unary                   -> unary

?atom: INTEGER                           -> integer
     | HEX                               -> hexadecimal
     | REAL                              -> real
     | STRING                            -> string
     | TRUE                              -> true
     | FALSE                             -> false
     | NAME                              -> name
     | "(" expr ")"

ASSIGN_OP: ":=" | "+=" | "-=" | "*=" | "/=" | /=(?!=)/
COMPARE_OP: "==" | "!=" | "<=" | ">=" | "<" | ">"
BIT_OR_OP: /\|(?!\|)/ | "^"
BIT_AND_OP: /&(?!&)/
SUM_OP: "+" | "-" | ".."
PRODUCT_OP: "*" | "/"
UNARY_OP: "-" | /!(?!=)/ | "~"
TRUE.2: /true\b/
FALSE.2: /false\b/
HEX.2: /0[xX][0-9a-fA-F]+\b/
REAL.2: /\d+\.\d+([eE][+-]?\d+)?\b/ | /\d+[eE][+-]?\d+\b/
INTEGER: /\d+\b/
STRING: /'[^']*'/ | /"[^"]*"/
NAME: /@?[A-Za-z_][A-Za-z0-9_]*/
_SEMI: ";"

%import common.WS
%ignore WS
"""


@lru_cache(maxsize=1)
def parser() -> lark.Lark:
    """The LALR(1) parser (built once; a few ms)."""
    return lark.Lark(GRAMMAR, parser="lalr", propagate_positions=True, maybe_placeholders=False)
