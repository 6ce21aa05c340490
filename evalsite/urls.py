from django.contrib import admin
from django.urls import path

from evalsite.core import views as core_views

admin.site.site_header = "Expressive VTTS — study administration"
admin.site.site_title = "Expressive VTTS"
admin.site.index_title = "Studies, stimuli and results"

urlpatterns = [
    path("healthz", core_views.healthz, name="healthz"),
    path("admin/", admin.site.urls),
]
