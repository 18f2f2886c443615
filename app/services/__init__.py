"""Services: the only code that coordinates the layers and commits or rolls back."""
