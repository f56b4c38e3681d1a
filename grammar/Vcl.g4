// The Vehicle Control Language (Kim, Shim, Sastry 2002, Figure 5), plus constants,
// named waypoints, constant expressions and repeat blocks. docs/vcl.md is the reference.
//
// This file is the one parser of VCL. Every decision is LL(1) so that the generated parser
// never needs adaptive prediction on the hot path. Keywords are case-insensitive: the lexer
// has a single IDENT rule and the front end (compiler/frontend.cpp) retypes an IDENT whose
// lower-cased text is a keyword into the K_* token declared below.
grammar Vcl;

tokens {
  K_TAKEOFFTO, K_HOVER, K_FLYTO, K_MOVETO, K_BANKTOTURN, K_LAND,
  K_ABS, K_REL, K_HEADING, K_AUTOHEADING, K_VEL, K_RADIUS, K_PASSBY, K_STOPOVER,
  K_DEG, K_RAD, K_SEC, K_MIN, K_MPS, K_KMPS, K_KMPH, K_FPS, K_KNOTS, K_MPH, K_M, K_FT,
  K_CONST, K_WAYPOINT, K_REPEAT
}

// ---- structure -------------------------------------------------------------------------

// A chunk is a run of whole top-level statements; the front end splits large files into
// chunks at top-level line breaks and parses them independently.
// Statements end at a newline or ';' (written inline: a rule per line break would cost a parse
// tree node each).
chunk : (statement | NEWLINE | SEMI)* EOF ;

statement
  : constDecl
  | waypointDecl
  | repeatBlock
  | takeoffTo
  | hover
  | flyTo
  | moveTo
  | bankToTurn
  | land
  ;

constDecl    : K_CONST IDENT ASSIGN expr ;
waypointDecl : K_WAYPOINT IDENT ASSIGN coord ;
repeatBlock  : K_REPEAT expr NEWLINE* block ;
block        : LBRACE (statement | NEWLINE | SEMI)* RBRACE ;

// ---- the flight commands of Figure 5 ----------------------------------------------------
// Units and frames are written inline rather than as rules of their own: a rule costs a parse
// tree node per use, and the error messages name the expected set just the same.

takeoffTo  : K_TAKEOFFTO coord (K_ABS | K_REL) ;
hover      : K_HOVER coord (K_ABS | K_REL) headingSpec? expr (K_SEC | K_MIN) ;
flyTo      : K_FLYTO coord (K_ABS | K_REL) flyOption* ;
moveTo     : K_MOVETO coord (K_ABS | K_REL) moveOption* ;
bankToTurn : K_BANKTOTURN expr (K_DEG | K_RAD) bankOption* ;
land       : K_LAND ;

flyOption
  : velocitySpec
  | K_PASSBY
  | K_STOPOVER
  | K_AUTOHEADING
  | headingSpec
  ;

moveOption
  : velocitySpec
  | K_AUTOHEADING
  | headingSpec
  ;

// Figure 5 writes the keywords as optional: {{radius} (radius) {m,ft}} {{vel} (velocity) ...}.
bankOption
  : K_RADIUS expr (K_M | K_FT)
  | velocitySpec
  | expr (K_M | K_FT | K_MPS | K_KMPS | K_KMPH | K_FPS | K_KNOTS | K_MPH)
  ;

// ---- operands ---------------------------------------------------------------------------

coord        : LPAREN expr COMMA expr COMMA expr RPAREN | IDENT ;
headingSpec  : K_HEADING ASSIGN expr (K_DEG | K_RAD) ;
velocitySpec : K_VEL expr (K_MPS | K_KMPS | K_KMPH | K_FPS | K_KNOTS | K_MPH) ;

// A constant expression: operands with optional signs, joined by + - * /. The grammar fixes
// what is valid; precedence (* / over + -, left to right, signs binding tightest) is applied
// when the front end builds the AST, so a literal costs one parse tree node, not three.
expr
  : (PLUS | MINUS)* (NUMBER | IDENT | LPAREN expr RPAREN)
    ((PLUS | MINUS | STAR | SLASH) (PLUS | MINUS)* (NUMBER | IDENT | LPAREN expr RPAREN))*
  ;

// ---- lexer ------------------------------------------------------------------------------
// Every token takes the blanks after it (SP), so that a blank costs no lexer round of its own:
// a skipped WS token runs a lexer action each time, about a sixth of all lexing. The front end
// trims token text, and WS remains for blanks at the very start of a chunk or a line.

NUMBER  : (DIGITS ('.' DIGITS?)? EXPONENT? | '.' DIGITS EXPONENT?) SP ;
IDENT   : [a-zA-Z_] [a-zA-Z_0-9]* SP ;
NEWLINE : ('\r'? '\n' | '\r') SP ;
LPAREN  : '(' SP ;
RPAREN  : ')' SP ;
LBRACE  : '{' SP ;
RBRACE  : '}' SP ;
COMMA   : ',' SP ;
SEMI    : ';' SP ;
ASSIGN  : '=' SP ;
PLUS    : '+' SP ;
MINUS   : '-' SP ;
STAR    : '*' SP ;
SLASH   : '/' SP ;
WS      : [ \t\f]+ -> skip ;
COMMENT : ('#' | '//') ~[\r\n]* -> skip ;
// Anything else becomes a token of its own, so that the parser reports it in context.
BAD_CHAR : . ;

fragment SP       : [ \t\f]* ;
fragment DIGITS   : [0-9]+ ;
fragment EXPONENT : [eE] [+-]? DIGITS ;
