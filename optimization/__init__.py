"""Drake refinement inside the TPP corridor, toppra timing, certification and reports."""
