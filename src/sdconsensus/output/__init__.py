"""What a reader sees: tables, figures and the article."""
