"""Fused per-step forms of the laws, generated at load time from their one source (never typed a second time).

A law's step is written once as a composition of small pure pieces (the autothrottle's PI, the speed
protection, the reference model, the surface clip, the direct law's core, ...), each the single source of its
equation. Calling them costs a Python function call each (about 0.1-0.2 us, a dozen per step). :func:`fuse`
rewrites the step's syntax tree so that the calls named in ``inline`` are replaced by the callee's own body
(parameters bound to the arguments, locals renamed apart), recursively, and compiles the result: the same
operations in the same order, so the fused step gives the same floats to the bit (``tests/test_fuse.py`` checks it
against the composed step on random inputs, and the hosts' flight logs are unchanged).

What can be inlined: a function or method whose body is statements followed by one final ``return`` (no other
``return``; ``raise`` is fine), called either as the whole right-hand side of an assignment or inside a simple
statement's expression (hoisted into a temporary just before that statement; not inside ``a if c else b``,
``and``/``or``, comprehensions or lambdas, where hoisting would change what is evaluated). The names a callee
reads from its own module are added to the fused function's globals (a clash with a different object there is an
error).

A module-level pure function marked with :func:`inlinable` is inlined wherever a fused body calls it by its name
(resolved in the calling function's own module, unless a local shadows it), without an entry in ``inline``: an
equation used several times by one piece (the speed protection's energy bound) is written once and costs no call
in the fused step, and the C translator (:mod:`autopilot.theory.compiled`), which translates no Python call, never
sees one.
"""

from __future__ import annotations

import ast
import copy
import inspect
import itertools
import math
import os
import textwrap
from collections.abc import Callable, Mapping
from typing import Any

from autopilot.theory.specialize import bind_args, can_bind

__all__ = ["fuse", "fused_method", "FuseError", "inlinable"]


def inlinable(fn: Callable) -> Callable:
    """Mark a module-level pure function (statements, one final ``return``) for :func:`fuse` to inline wherever a
    fused body calls it by its name. Returns ``fn`` itself: unfused callers call it as usual."""
    fn.__fuse_inline__ = True
    return fn


class FuseError(ValueError):
    """A call cannot be inlined as asked (the message names the function and the reason)."""


def _parse_function(fn: Callable) -> ast.FunctionDef:
    """The syntax tree of ``fn`` from its source file, checked against the loaded code (a file edited since the
    module was imported would otherwise hand back other lines)."""
    try:
        src = textwrap.dedent(inspect.getsource(fn))
        node = ast.parse(src).body[0]
    except (OSError, TypeError, SyntaxError, IndexError) as exc:
        raise FuseError(f"{getattr(fn, '__qualname__', fn)}: no source to fuse ({exc})") from None
    code = getattr(inspect.unwrap(fn), "__code__", None)
    if not isinstance(node, ast.FunctionDef) or code is None or node.name != fn.__name__ or \
            [a.arg for a in node.args.args] != list(code.co_varnames[:code.co_argcount]):
        raise FuseError(f"{fn.__qualname__}: its source does not match the loaded function (file changed?)")
    return node


def _call_key(func: ast.expr) -> str:
    return ast.unparse(func)


class _Renamer(ast.NodeTransformer):
    def __init__(self, mapping: Mapping[str, str]):
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.mapping:
            return ast.copy_location(ast.Name(id=self.mapping[node.id], ctx=node.ctx), node)
        return node


class _Constants(ast.NodeTransformer):
    def __init__(self, mapping: Mapping[str, ast.Constant]):
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.mapping and isinstance(node.ctx, ast.Load):
            return ast.copy_location(ast.Constant(value=self.mapping[node.id].value), node)
        return node


def _locals_of(fn_node: ast.FunctionDef) -> set[str]:
    names = {a.arg for a in fn_node.args.args + fn_node.args.kwonlyargs}
    for node in ast.walk(fn_node):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
    return names


class _Fuser:
    def __init__(self, inline: Mapping[str, Callable], globals_: dict[str, Any]):
        self.inline = dict(inline)
        self.globals = globals_
        self.counter = itertools.count()
        self.parsed: dict[Callable, ast.FunctionDef] = {}
        self.scopes: list[tuple[Mapping[str, Any], set[str]]] = []
        """(module globals, local names) of the function whose body is being inlined into, innermost last"""
        self.marked: list[Callable] = []
        """the :func:`inlinable` functions inlined (their source files are part of the cache's check)"""

    def _target(self, func: ast.expr) -> Callable | None:
        """The function a call to ``func`` inlines: the ``inline`` entry of its text, else an :func:`inlinable`
        function of that name in the calling function's module (not shadowed by a local), else None."""
        key = _call_key(func)
        if key in self.inline:
            return self.inline[key]
        if isinstance(func, ast.Name) and self.scopes:
            g, local = self.scopes[-1]
            v = g.get(func.id)
            if func.id not in local and getattr(v, "__fuse_inline__", False) is True:
                if v not in self.marked:
                    self.marked.append(v)
                return v
        return None

    def inlined_body(self, fn: Callable, node: ast.FunctionDef) -> list[ast.stmt]:
        """``node``'s body (the function ``fn``) with the calls it makes inlined, in ``fn``'s own scope."""
        self.scopes.append((getattr(inspect.unwrap(fn), "__globals__", {}), _locals_of(node)))
        try:
            return self._block(node.body)
        finally:
            self.scopes.pop()

    # ----------------------------------------------------------------------------------------------- callees
    def _callee(self, fn: Callable) -> tuple[Callable, ast.FunctionDef]:
        key = fn
        if key not in self.parsed:
            node = _parse_function(fn)
            body = list(node.body)
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                body = body[1:]  # docstring
            if not body or not isinstance(body[-1], ast.Return) or body[-1].value is None:
                raise FuseError(f"{fn.__qualname__}: needs a final 'return <value>'")
            if any(isinstance(n, ast.Return) for stmt in body[:-1] for n in ast.walk(stmt)):
                raise FuseError(f"{fn.__qualname__}: a 'return' before the last statement cannot be inlined")
            node.body = body
            node.body = self.inlined_body(fn, node)  # inline what the callee calls, first
            self.parsed[key] = node
            self._import_globals(fn, node)
        return fn, self.parsed[key]

    def _import_globals(self, fn: Callable, node: ast.FunctionDef) -> None:
        local = _locals_of(node)
        g = getattr(inspect.unwrap(fn), "__globals__", {})
        for n in ast.walk(node):
            if isinstance(n, ast.Name) and n.id not in local and n.id in g:
                if n.id in self.globals and self.globals[n.id] is not g[n.id]:
                    raise FuseError(f"{fn.__qualname__}: global {n.id!r} differs from the caller's")
                self.globals[n.id] = g[n.id]

    def _expand(self, call: ast.Call, target: ast.expr) -> list[ast.stmt]:
        """Statements that compute ``call`` into ``target`` with the callee's body."""
        key = _call_key(call.func)
        fn, node = self._callee(self._target(call.func))
        if any(isinstance(a, ast.Starred) for a in call.args) or any(k.arg is None for k in call.keywords):
            raise FuseError(f"{key}: *args / **kwargs calls cannot be inlined")
        params = [a.arg for a in node.args.args]
        defaults = node.args.defaults
        bound: dict[str, ast.expr] = {}
        args = list(call.args)
        if isinstance(call.func, ast.Attribute) and params and params[0] == "self":
            # a method called on an object: self is the receiver
            bound["self"] = call.func.value
            params_rest = params[1:]
        else:
            params_rest = params
        if len(args) > len(params_rest):
            raise FuseError(f"{key}: too many arguments")
        for p, a in zip(params_rest, args):
            bound[p] = a
        for k in call.keywords:
            if k.arg in bound or k.arg not in params:
                raise FuseError(f"{key}: bad keyword {k.arg!r}")
            bound[k.arg] = k.value
        first_default = len(params) - len(defaults)
        for i, p in enumerate(params):
            if p not in bound:
                if i < first_default:
                    raise FuseError(f"{key}: parameter {p!r} not given")
                bound[p] = defaults[i - first_default]
        tag = f"_f{next(self.counter)}_"
        rename = {name: tag + name for name in _locals_of(node)}
        stored = {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        out: list[ast.stmt] = []
        constants: dict[str, ast.Constant] = {}
        for p in params:
            arg = bound[p]
            if p not in stored and isinstance(arg, ast.Name):
                rename[p] = arg.id  # a caller's local passed straight in: no copy (the callee never assigns it)
            elif p not in stored and isinstance(arg, ast.Constant):
                constants[rename[p]] = arg
            else:
                out.append(ast.Assign(targets=[ast.Name(id=rename[p], ctx=ast.Store())], value=arg))
        body = [_Constants(constants).visit(_Renamer(rename).visit(copy.deepcopy(s))) for s in node.body]
        out.extend(body[:-1])
        out.append(ast.Assign(targets=[target], value=body[-1].value))
        return out

    # ------------------------------------------------------------------------------------------------ caller
    def _hoist(self, stmt: ast.stmt) -> list[ast.stmt]:
        """Inline the calls inside a simple statement: each becomes a temporary computed just before it."""
        pre: list[ast.stmt] = []
        fuser = self

        class Hoist(ast.NodeTransformer):
            def visit_Call(self, node: ast.Call) -> ast.AST:
                self.generic_visit(node)
                if fuser._target(node.func) is None:
                    return node
                tmp = f"_t{next(fuser.counter)}"
                pre.extend(fuser._expand(node, ast.Name(id=tmp, ctx=ast.Store())))
                return ast.copy_location(ast.Name(id=tmp, ctx=ast.Load()), node)

            def _guard(self, node):
                for n in ast.walk(node):
                    if isinstance(n, ast.Call) and fuser._target(n.func) is not None:
                        raise FuseError(f"{_call_key(n.func)}: cannot be inlined inside {type(node).__name__} "
                                        "(conditional evaluation)")
                return node

            visit_IfExp = visit_BoolOp = visit_Lambda = visit_ListComp = visit_GeneratorExp = _guard
            visit_DictComp = visit_SetComp = _guard

        if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and isinstance(stmt.value, ast.Call) \
                and self._target(stmt.value.func) is not None:
            call = stmt.value
            new_args = []
            for a in call.args:
                new_args.append(Hoist().visit(a))
            call.args = new_args
            return pre + self._expand(call, stmt.targets[0])
        new = Hoist().visit(stmt)
        return pre + [new]

    def _inlines_in(self, node: ast.AST) -> bool:
        return any(isinstance(n, ast.Call) and self._target(n.func) is not None for n in ast.walk(node))

    def _block(self, stmts: list[ast.stmt]) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for s in stmts:
            if isinstance(s, ast.Assign) and len(s.targets) == 1 and isinstance(s.value, ast.IfExp) \
                    and (self._inlines_in(s.value.body) or self._inlines_in(s.value.orelse)):
                # ``x = a if c else b`` with a call to inline in a branch: the same as an if/else statement that
                # assigns x in both branches (only the taken branch is evaluated, as in the expression)
                e = s.value
                s = ast.copy_location(ast.If(test=e.test, body=[ast.Assign(targets=[s.targets[0]], value=e.body)],
                                             orelse=[ast.Assign(targets=[copy.deepcopy(s.targets[0])],
                                                                value=e.orelse)]), s)
            if isinstance(s, ast.If):
                test_pre = self._hoist(ast.Expr(value=s.test))
                s.test = test_pre[-1].value
                out.extend(test_pre[:-1])
                s.body = self._block(s.body)
                s.orelse = self._block(s.orelse)
                out.append(s)
            elif isinstance(s, (ast.For, ast.While, ast.With, ast.Try, ast.FunctionDef, ast.ClassDef)):
                for n in ast.walk(s):
                    if isinstance(n, ast.Call) and self._target(n.func) is not None:
                        raise FuseError(f"{_call_key(n.func)}: cannot be inlined inside {type(s).__name__}")
                out.append(s)
            else:
                out.extend(self._hoist(s))
        return out


_SCALARS = (bool, int, float, str, type(None))


def _is_constant(v: Any) -> bool:
    return isinstance(v, _SCALARS) or (isinstance(v, tuple) and all(_is_constant(e) for e in v))


def _stored_counts(node: ast.AST) -> dict[str, int]:
    counts: dict[str, int] = {}
    for n in ast.walk(node):
        if isinstance(n, ast.Name) and isinstance(n.ctx, (ast.Store, ast.Del)):
            counts[n.id] = counts.get(n.id, 0) + 1
    for a in node.args.args + node.args.kwonlyargs:
        counts[a.arg] = counts.get(a.arg, 0) + 1
    return counts


def _pure(node: ast.expr) -> bool:
    return all(isinstance(n, (ast.Name, ast.Attribute, ast.Constant, ast.Tuple, ast.Load)) for n in ast.walk(node))


def _drop_dead(fn_node: ast.FunctionDef) -> None:
    """Remove assignments to names never read whose value reads only names, attributes and constants (no call).

    Repeated until none is left (a removal can leave another assignment unread). One walk of the tree counts the
    loads of each name; a removal then takes its own loads off the counts, so the repetition runs over the
    candidate assignments only, not the tree (the fixed point is the same whatever the order: a removal only
    lowers counts; ``tests/test_campspeed.py`` checks the trees against the sweep-the-tree form)."""
    loads: dict[str, int] = {}
    blocks: list[tuple[ast.AST, str, list]] = []
    for n in ast.walk(fn_node):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load):
            loads[n.id] = loads.get(n.id, 0) + 1
        for field in ("body", "orelse"):
            block = getattr(n, field, None)
            if isinstance(block, list) and block and isinstance(block[0], ast.stmt):
                blocks.append((n, field, block))
    candidates = []
    for _, _, block in blocks:
        for stmt in block:
            if isinstance(stmt, ast.Assign) and _pure(stmt.value):
                names = [tn for tg in stmt.targets for tn in (tg.elts if isinstance(tg, ast.Tuple) else [tg])]
                if all(isinstance(tn, ast.Name) for tn in names):
                    value_loads = [v.id for v in ast.walk(stmt.value) if isinstance(v, ast.Name)
                                   and isinstance(v.ctx, ast.Load)]
                    candidates.append((stmt, [tn.id for tn in names], value_loads))
    removed: set[int] = set()
    changed = True
    while changed:
        changed = False
        for stmt, targets, value_loads in candidates:
            if id(stmt) not in removed and all(loads.get(t, 0) == 0 for t in targets):
                removed.add(id(stmt))
                for name in value_loads:
                    loads[name] -= 1
                changed = True
    if removed:
        for n, field, block in blocks:
            kept = [s for s in block if id(s) not in removed]
            if len(kept) != len(block):
                setattr(n, field, kept or [ast.Pass()])


_UNROLL_MAX = 64
"""Most iterations of a loop :class:`_Specializer` unrolls (a longer one stays a loop)."""


def _substitute(node: ast.AST, name: str, value: int) -> ast.AST:
    """A copy of ``node`` with every load of ``name`` replaced by the constant ``value``."""
    return _Constants({name: ast.Constant(value=value)}).visit(copy.deepcopy(node))


class _Specializer(ast.NodeTransformer):
    """Partial evaluation against one instance: names bound once to attribute chains of ``self`` are known, and
    every load of a known scalar (or tuple of scalars) becomes a constant in the code.

    Also: the test of an ``if`` or a conditional expression whose value is known (an ``is None`` on a known
    object or on a name bound once to a tuple display, which is never None; a known tuple's truth) keeps only its
    branch, and the names the dropped branch assigned count once less (a name then assigned once is known as
    above); ``len`` of a known tuple and int arithmetic on constants are folded; a ``for`` over ``range`` of
    constants, and ``tuple(<expr> for k in range(...))``, are unrolled (at most :data:`_UNROLL_MAX` iterations,
    no ``break``/``continue``/``else``), the loop variable a constant in each copy, so that a loop over a grid
    whose size the instance fixes becomes straight-line code with constant indices."""

    _MISSING = object()

    def __init__(self, env: dict[str, Any], single: set[str], globals_: dict[str, Any], self_name: str = "",
                 counts: dict[str, int] | None = None):
        self.env = env
        self.self_name = self_name
        self.single = single
        self.globals = globals_
        self.injected: dict[int, str] = {}
        self.counts = dict(counts or {})
        self.looped: set[str] = set()  # names stored in an unrolled loop: never single
        self.tuples: set[str] = set()  # names bound once to a tuple display (never None)

    def _drop(self, stmts: list[ast.stmt]) -> None:
        """``stmts`` are not in the code any more: the names they assign count once less per store."""
        for n in (n for st in stmts for n in ast.walk(st)):
            if isinstance(n, ast.Name) and isinstance(n.ctx, (ast.Store, ast.Del)) and n.id in self.counts:
                self.counts[n.id] -= 1
                if self.counts[n.id] == 1 and n.id not in self.looped and n.id != self.self_name:
                    self.single.add(n.id)

    def _builtin(self, node: ast.expr, name: str) -> bool:
        """``node`` is the name of the builtin ``name`` (not shadowed by a global or a local)."""
        import builtins

        return isinstance(node, ast.Name) and node.id == name and node.id not in self.counts \
            and self.globals.get(name, getattr(builtins, name)) is getattr(builtins, name)

    def _known_truth(self, node: ast.expr) -> bool | None:
        """The truth of a test whose value is known here (a constant, a known tuple / scalar / None), else None."""
        if isinstance(node, ast.Constant):
            return bool(node.value)
        v = self.value_of(node)
        if v is not self._MISSING and (v is None or isinstance(v, (tuple, bool, int, float, str))):
            return bool(v)
        return None

    def _global_for(self, v: Any) -> str:
        """A global name holding the known object ``v`` (one dict lookup at run time instead of a chain)."""
        name = self.injected.get(id(v))
        if name is None:
            name = self.injected[id(v)] = f"_known{len(self.injected)}"
            self.globals[name] = v
            self.env[name] = v
        return name

    def value_of(self, node: ast.expr) -> Any:
        if isinstance(node, ast.Name) and node.id in self.env:
            return self.env[node.id]
        if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load):
            base = self.value_of(node.value)
            if base is self._MISSING:
                return base
            try:
                return getattr(base, node.attr)
            except AttributeError:
                return self._MISSING
        if isinstance(node, ast.Subscript) and isinstance(node.ctx, ast.Load) and isinstance(node.slice, ast.Constant) \
                and type(node.slice.value) is int:
            base = self.value_of(node.value)  # a known tuple (immutable) at a constant index, e.g. self.limits[1]
            if isinstance(base, tuple) and -len(base) <= node.slice.value < len(base):
                return base[node.slice.value]
            return self._MISSING
        if isinstance(node, ast.Constant):
            return node.value
        return self._MISSING

    def bind(self, target: ast.expr, value: ast.expr) -> None:
        if isinstance(target, ast.Tuple) and isinstance(value, ast.Tuple) and len(target.elts) == len(value.elts):
            for t_, v_ in zip(target.elts, value.elts):
                self.bind(t_, v_)
            return
        v = self.value_of(value)
        if v is self._MISSING:
            return
        self._bind_value(target, v)

    def _bind_value(self, target: ast.expr, v: Any) -> None:
        if isinstance(target, ast.Tuple):
            if isinstance(v, tuple) and len(v) == len(target.elts):
                for t_, v_ in zip(target.elts, v):
                    self._bind_value(t_, v_)
        elif isinstance(target, ast.Name) and target.id in self.single:
            self.env[target.id] = v

    def visit_Assign(self, node: ast.Assign) -> ast.AST:
        node.value = self.visit(node.value)
        if len(node.targets) == 1:
            self.bind(node.targets[0], node.value)
            t = node.targets[0]
            if isinstance(t, ast.Name) and isinstance(node.value, ast.Tuple) and t.id in self.single:
                self.tuples.add(t.id)
        return node

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        # `x is None` / `x is not None` on a known object: a constant (the branch it guards folds away)
        if len(node.ops) == 1 and isinstance(node.ops[0], (ast.Is, ast.IsNot)):
            left, right = self.value_of(node.left), self.value_of(node.comparators[0])
            if left is not self._MISSING and right is not self._MISSING:
                res = (left is right) if isinstance(node.ops[0], ast.Is) else (left is not right)
                return ast.copy_location(ast.Constant(value=res), node)
            if right is None and isinstance(node.left, ast.Name) and node.left.id in self.tuples \
                    and node.left.id in self.single:
                # a name bound once to a tuple display is a tuple, never None
                return ast.copy_location(ast.Constant(value=isinstance(node.ops[0], ast.IsNot)), node)
        self.generic_visit(node)
        if all(isinstance(e, ast.Constant) for e in [node.left, *node.comparators]):
            # every operand known: evaluate it now (constants only, no names)
            expr = ast.fix_missing_locations(ast.Expression(body=node))
            return ast.copy_location(ast.Constant(value=eval(compile(expr, "<fold>", "eval"), {})), node)  # noqa: S307
        return node

    @staticmethod
    def _truth(node: ast.expr) -> ast.expr:
        """A test (only its truth is used) without the constant operands of ``and`` / ``or`` that cannot decide it
        (``True and x`` -> ``x``, ``x or False`` -> ``x``)."""
        if isinstance(node, ast.BoolOp):
            neutral = isinstance(node.op, ast.And)
            values = [_Specializer._truth(v) for v in node.values]
            values = [v for v in values if not (isinstance(v, ast.Constant) and bool(v.value) is neutral)]
            if not values:
                return ast.copy_location(ast.Constant(value=neutral), node)
            if len(values) == 1:
                return values[0]
            node.values = values
        return node

    def visit_If(self, node: ast.If) -> Any:
        known = self._known_truth(node.test)
        node.test = ast.Constant(value=known) if known is not None else self._truth(self.visit(node.test))
        if isinstance(node.test, ast.Constant):
            kept = node.body if node.test.value else node.orelse
            self._drop(node.orelse if node.test.value else node.body)
            out = []
            for s in kept:
                r = self.visit(s)
                out.extend(r if isinstance(r, list) else [r])
            return out or [ast.Pass()]
        node.body = [r for s in node.body for r in ((lambda v: v if isinstance(v, list) else [v])(self.visit(s)))]
        node.orelse = [r for s in node.orelse for r in ((lambda v: v if isinstance(v, list) else [v])(self.visit(s)))]
        if not node.body:
            node.body = [ast.Pass()]
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.env and node.id != self.self_name:
            v = self.env[node.id]
            if _is_constant(v):
                return ast.copy_location(ast.Constant(value=v), node)
            if not node.id.startswith("_known"):
                # a known object (a compiled function, a frozen record): one global lookup, so the local that held
                # it (e.g. an element of an unpacked configuration tuple) is no longer read and its store drops
                return ast.copy_location(ast.Name(id=self._global_for(v), ctx=ast.Load()), node)
        return node

    def _fold_load(self, node: ast.expr) -> ast.AST:
        """A loaded attribute or subscript whose value is known: the constant, or one global lookup."""
        if isinstance(node.ctx, ast.Load):
            v = self.value_of(node)
            if v is not self._MISSING:
                if _is_constant(v):
                    return ast.copy_location(ast.Constant(value=v), node)
                return ast.copy_location(ast.Name(id=self._global_for(v), ctx=ast.Load()), node)
        self.generic_visit(node)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        return self._fold_load(node)

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        return self._fold_load(node)

    def _range(self, node: ast.expr) -> range | None:
        """The values of ``range(<constant ints>)`` (at most :data:`_UNROLL_MAX`), else None."""
        if not (isinstance(node, ast.Call) and self._builtin(node.func, "range") and not node.keywords
                and 1 <= len(node.args) <= 3):
            return None
        args = [self.visit(a) for a in node.args]
        if not all(isinstance(a, ast.Constant) and type(a.value) is int for a in args):
            return None
        r = range(*(a.value for a in args))
        return r if len(r) <= _UNROLL_MAX else None

    def visit_For(self, node: ast.For) -> Any:
        r = self._range(node.iter)
        loops_out = any(isinstance(n, (ast.Break, ast.Continue)) for st in node.body for n in ast.walk(st))
        if r is None or not isinstance(node.target, ast.Name) or node.orelse or loops_out:
            self.generic_visit(node)
            return node
        name = node.target.id
        stored = {n.id for st in node.body for n in ast.walk(st)
                  if isinstance(n, ast.Name) and isinstance(n.ctx, (ast.Store, ast.Del))}
        if name in stored:
            self.generic_visit(node)
            return node
        self.looped |= stored | {name}
        self.single -= stored | {name}
        out: list[ast.stmt] = []
        for v in r:
            for st in node.body:
                res = self.visit(_substitute(st, name, v))
                out.extend(res if isinstance(res, list) else [res])
        if len(r):  # after the loop its variable holds the last value (as in Python)
            out.append(ast.copy_location(ast.Assign(targets=[ast.Name(id=name, ctx=ast.Store())],
                                                    value=ast.Constant(value=r[-1])), node))
        return out or [ast.Pass()]

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        a, b = node.left, node.right
        if isinstance(a, ast.Constant) and isinstance(b, ast.Constant) and type(a.value) is int \
                and type(b.value) is int and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)):
            expr = ast.fix_missing_locations(ast.Expression(body=node))
            return ast.copy_location(ast.Constant(value=eval(compile(expr, "<fold>", "eval"), {})), node)  # noqa: S307
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        # len of a known tuple; tuple(<expr> for k in range(<constants>)) unrolled into a tuple display
        if self._builtin(node.func, "len") and len(node.args) == 1 and not node.keywords:
            v = self.value_of(node.args[0])
            if isinstance(v, tuple):
                return ast.copy_location(ast.Constant(value=len(v)), node)
        if self._builtin(node.func, "tuple") and len(node.args) == 1 and not node.keywords \
                and isinstance(node.args[0], ast.GeneratorExp) and len(node.args[0].generators) == 1:
            gen = node.args[0].generators[0]
            r = self._range(gen.iter)
            if r is not None and isinstance(gen.target, ast.Name) and not gen.ifs and not gen.is_async:
                elts = [self.visit(_substitute(node.args[0].elt, gen.target.id, v)) for v in r]
                return ast.copy_location(ast.Tuple(elts=elts, ctx=ast.Load()), node)
        # a compiled law (known) called with some arguments known: those folded into its generated source
        # (:func:`autopilot.theory.specialize.bind_args`, the same floats), e.g. the parameter tuple ``*P``
        self.generic_visit(node)
        fn = self.value_of(node.func)
        if fn is self._MISSING or node.keywords or not can_bind(fn):
            return node
        args: list[ast.expr] = []
        for a in node.args:
            if isinstance(a, ast.Starred):
                if not (isinstance(a.value, ast.Constant) and isinstance(a.value.value, tuple)):
                    return node
                args.extend(ast.Constant(value=v) for v in a.value.value)
            else:
                args.append(a)
        values = {i: a.value for i, a in enumerate(args) if isinstance(a, ast.Constant)}
        code = getattr(fn, "__code__", None)
        if not values or code is None or code.co_argcount != len(args):
            return node
        bound = bind_args(fn, values)
        if bound is None:
            return node
        return ast.copy_location(ast.Call(func=ast.Name(id=self._global_for(bound), ctx=ast.Load()),
                                          args=[a for i, a in enumerate(args) if i not in values], keywords=[]), node)

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        known = self._known_truth(node.test)
        node.test = ast.Constant(value=known) if known is not None else self.visit(node.test)
        if isinstance(node.test, ast.Constant):
            return self.visit(node.body if node.test.value else node.orelse)
        node.body, node.orelse = self.visit(node.body), self.visit(node.orelse)
        return node


def fused_method(instance: Any, fn: Callable, inline: Mapping[str, Callable]) -> Callable:
    """``fn`` fused and specialized for ``instance``, bound to it; where it cannot be generated (no source, e.g. a
    byte-compiled install, or a source file changed under a running process) the composed ``fn`` itself, with a
    warning: slower, never different."""
    from types import MethodType

    try:
        return MethodType(fuse(fn, inline, instance=instance), instance)
    except FuseError as exc:
        import warnings

        warnings.warn(f"flying the composed {fn.__qualname__} (not fused): {exc}", RuntimeWarning, stacklevel=2)
        return MethodType(fn, instance)


_INLINED: dict[tuple, tuple[str, dict[str, Any], tuple, tuple | None]] = {}
"""(the callees are kept in the entry, so their ids in the key stay theirs; the last item: the stamps of the
:func:`inlinable` functions found while inlining, checked on a hit)"""


def _stamps(fns) -> tuple | None:
    """``(file, mtime_ns, size)`` of the files the functions ``fns`` were loaded from; None if one has none."""
    out = set()
    for f in fns:
        code = getattr(inspect.unwrap(f), "__code__", None)
        if code is None:
            return None
        try:
            st = os.stat(code.co_filename)
        except OSError:
            return None
        out.add((code.co_filename, st.st_mtime_ns, st.st_size))
    return tuple(sorted(out))


def _inlined(fn: Callable, inline: Mapping[str, Callable]) -> tuple[ast.FunctionDef, dict[str, Any]]:
    """``fn``'s tree with the ``inline`` calls expanded and its globals, a fresh copy of what is cached per
    ``(fn, inline)`` (the expansion is the same for every instance; a law built per campaign flight reuses it)."""
    # the source files' size and modification time are part of the key: a file changed under the process is
    # checked again, as on a miss (what inspect's line cache looks at; reading the sources each time cost 5 ms)
    sources = _stamps((fn, *inline.values()))
    key = (fn, tuple(sorted((k, id(v)) for k, v in inline.items())), sources)
    hit = _INLINED.get(key) if sources is not None else None
    if hit is not None and hit[3] is not None and _stamps(hit[2][len(inline):]) != hit[3]:
        hit = None  # an inlinable function's file changed under the process
    if hit is None:
        node = _parse_function(fn)
        node.decorator_list = []
        g = dict(getattr(inspect.unwrap(fn), "__globals__", {}))
        fuser = _Fuser(inline, g)
        node.body = fuser.inlined_body(fn, node)
        # kept as source: parsing it again is cheaper than a deep copy of the tree, and gives the same tree
        hit = _INLINED[key] = (ast.unparse(ast.fix_missing_locations(node)), g,
                               tuple(inline.values()) + tuple(fuser.marked), _stamps(fuser.marked))
    return ast.parse(hit[0]).body[0], dict(hit[1])


def fuse(fn: Callable, inline: Mapping[str, Callable], name: str | None = None, instance: Any = None) -> Callable:
    """``fn`` with the calls named in ``inline`` replaced by their callees' bodies, compiled.

    Parameters
    ----------
    fn : function
        The one source (e.g. a law's ``step``, as the plain function ``Class.step``).
    inline : mapping of str to function
        Call expressions as written in the source (``"at.step"``, ``"clip"``, ``"self._rudder.rudder"``) to the
        functions they call (``Autothrottle.step``, ``clip``, ``SideslipRudder.rudder``); the mapping applies in
        the callees' bodies too.
    instance : object, optional
        Specialize for this instance (``self`` of a method): every name bound once to an attribute chain of
        ``self`` is known, and its scalar values (and tuples of them) are written into the code as constants, so
        the fused step reads no configuration at run time. Valid for objects that do not change after
        construction, as the laws (pure; configuration in frozen dataclasses).

    Returns
    -------
    function
        The fused function (same signature); its source is in ``fused.__fused_source__``.
    """
    node, g = _inlined(fn, inline)
    if instance is not None:
        counts = _stored_counts(node)
        single = {n for n, k in counts.items() if k == 1}
        self_name = node.args.args[0].arg
        known = {self_name: instance}
        # the math module's constants (pi) are known too
        known.update({k: v for k, v in g.items() if v is math and k not in counts})
        node = _Specializer(known, single - {self_name}, g, self_name, counts).visit(node)
        _drop_dead(node)
    node.name = name or f"{fn.__name__}_fused"
    module = ast.fix_missing_locations(ast.Module(body=[node], type_ignores=[]))
    source = ast.unparse(module)
    ns: dict[str, Any] = {}
    # compiled from the tree (the source is for reading): a negative constant stays one constant, ``(-2.0) ** x``
    exec(compile(module, f"<fused {fn.__qualname__}>", "exec"), g, ns)  # noqa: S102 - our own source, rewritten
    out = ns[node.name]
    out.__fused_source__ = source
    out.__fused_tree__ = module  # what was compiled (the C backend translates it: autopilot.theory.compiled)
    out.__doc__ = fn.__doc__
    return out
