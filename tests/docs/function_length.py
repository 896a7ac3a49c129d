#!/usr/bin/env python3
"""Fails when a function body in src/, include/, tools/ or python/ is longer than LIMIT lines.

A body is counted from its opening brace to its closing one (the lines between them), lambdas
and local classes included in the function that holds them. Comments and string literals are
blanked first, so their braces do not count. Usage: function_length.py SOURCE_DIR [LIMIT]
"""
import pathlib
import re
import sys

FOLDERS = ("src", "include", "tools", "python")
CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else|try)\s*$")


def blank(text):
    """The text with comments, string and character literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'" and not (c == "'" and i > 0 and text[i - 1].isalnum()):  # 1'000 is a digit separator
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (min(j + 1, n) - i))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def is_function_body(before):
    """Whether a brace preceded by `before` (blanked source) opens a function's body."""
    head = before.rstrip()
    head = re.sub(r"(\s*\b(const|override|final|noexcept|mutable)\b)+$", "", head)
    head = re.sub(r"\s*->\s*[\w:<>,\s&*]+$", "", head)  # trailing return type
    if not head.endswith(")"):
        return False
    depth, k = 0, len(head) - 1  # the word before the matching '(' must not be a control keyword
    while k >= 0:
        depth += {")": 1, "(": -1}.get(head[k], 0)
        if depth == 0:
            break
        k -= 1
    return not CONTROL.search(head[:k])


def long_bodies(path, limit):
    text = blank(path.read_text(errors="replace"))
    line_of = [0] * (len(text) + 1)
    line = 1
    for i, c in enumerate(text):
        line_of[i] = line
        line += c == "\n"
    found, stack, last = [], [], 0  # stack: (index of '{', its signature if it opens a function)
    for i, c in enumerate(text):
        if c in ";}":
            if c == "}" and stack:
                start, signature = stack.pop()
                body = line_of[i] - line_of[start] - 1
                if signature is not None and body > limit:
                    found.append((line_of[start], body, signature))
            last = i + 1
        elif c == "{":
            inside_function = any(signature is not None for _, signature in stack)
            opens = not inside_function and is_function_body(text[last:i])
            stack.append((i, " ".join(text[last:i].split())[-90:] if opens else None))
            last = i + 1
    return found


def main():
    root = pathlib.Path(sys.argv[1])
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else 80
    failures = []
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*")):
            if path.suffix in (".cpp", ".hpp", ".h", ".cc") and path.is_file():
                name = str(path.relative_to(root))
                failures += [f"{name}:{line}: {body} lines: {signature}" for line, body, signature in long_bodies(path, limit)]
    for f in failures:
        print(f)
    if failures:
        print(f"{len(failures)} function bodies over {limit} lines: break them into named steps")
        return 1
    print(f"no function body over {limit} lines in {', '.join(FOLDERS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
