"""Task definitions: each builds a toolkit Problem (and its MuJoCo scene), no side effects."""
