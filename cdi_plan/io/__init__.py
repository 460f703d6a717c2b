"""Readers and writers of cdi's file formats (transitions JSONL, PDDL)."""
